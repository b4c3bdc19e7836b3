// The primary rays of a pixel and how its samples make its colour: the GPU's copy of
// View::sample_direction and scene::pixel_sample (src/scene/samples.rs, which says why
// the samples lie where they do).

#ifndef PAPRSEK_CAMERA_GLSL
#define PAPRSEK_CAMERA_GLSL

// mix32 on the host.
uint mix32(uint v) {
    v ^= v >> 16;
    v *= 0x7feb352du;
    v ^= v >> 15;
    v *= 0x846ca68bu;
    v ^= v >> 16;
    return v;
}

// Sample `index` of `samples` in pixel (px, py): its position in the pixel from the
// top-left corner (xy), and its weight in the box filter (z).
real3 pixel_sample(uint samples, uint index, uint px, uint py) {
    if (samples <= 1u) return real3(0.5, 0.5, 1.0);
    uint rows = uint(sqrt(float(samples)));
    if ((rows + 1u) * (rows + 1u) <= samples) rows += 1u;
    if (rows * rows > samples) rows -= 1u;
    uint base = samples / rows;
    uint extra = samples % rows;
    uint wide = extra * (base + 1u);
    uint row, column, cells;
    if (index < wide) {
        row = index / (base + 1u);
        column = index % (base + 1u);
        cells = base + 1u;
    } else {
        row = extra + (index - wide) / base;
        column = (index - wide) % base;
        cells = base;
    }
    uint h = mix32(px ^ mix32(py ^ mix32(index)));
    // The top 24 bits: exact in float32.
    real jx = real(h >> 8u) * (1.0 / 16777216.0);
    real jy = real(mix32(h) >> 8u) * (1.0 / 16777216.0);
    return real3((real(column) + jx) / real(cells), (real(row) + jy) / real(rows),
                 1.0 / (real(rows) * real(cells)));
}

// The sample of the frame's pixel `pixel` (row-major, row 0 at the top) that this
// dispatch traces (step.sample_index of frame.counts.z).
real3 frame_sample(uint pixel) {
    uint width = frame.size.x;
    return pixel_sample(frame.counts.z, step.sample_index, pixel % width, pixel / width);
}

// Unit direction of the primary ray through the frame sample of `pixel`:
// forward + right (x - w/2 + sx) + up (h/2 - y - sy).
real3 primary_direction(uint pixel) {
    uint width = frame.size.x;
    uint height = frame.size.y;
    real3 s = frame_sample(pixel);
    real dx = real(pixel % width) - real(width) / 2.0 + s.x;
    real dy = real(height) / 2.0 - real(pixel / width) - s.y;
    return normalize(frame.forward.xyz + frame.right.xyz * dx + frame.up.xyz * dy);
}

// Stores this dispatch's sample colour c of the tile's pixel i (frame pixel `pixel`): the
// frame buffer holds the weighted sum of the samples so far, which the last sample
// completes. With one sample, the colour itself.
void store_sample(uint i, uint pixel, real3 c) {
    if (frame.counts.z <= 1u) {
        write_pixel(i, c);
        return;
    }
    real3 weighted = frame_sample(pixel).z * c;
    if (step.sample_index == 0u) {
        write_pixel(i, weighted);
    } else {
        write_pixel(i, real3(pixels[PIXEL_FLOATS * i], pixels[PIXEL_FLOATS * i + 1u], pixels[PIXEL_FLOATS * i + 2u]) + weighted);
    }
}

#endif
