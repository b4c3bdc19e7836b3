// The primary ray of a pixel: the float32 twin of View::primary_direction.

#ifndef PAPRSEK_CAMERA_GLSL
#define PAPRSEK_CAMERA_GLSL

// Unit direction of the primary ray through the centre of `pixel` (row-major, row 0 at
// the top): forward + right (x - w/2 + 0.5) + up (h/2 - y - 0.5).
vec3 primary_direction(uint pixel) {
    uint width = frame.size.x;
    uint height = frame.size.y;
    float dx = float(pixel % width) - float(width) / 2.0 + 0.5;
    float dy = float(height) / 2.0 - float(pixel / width) - 0.5;
    return normalize(frame.forward.xyz + frame.right.xyz * dx + frame.up.xyz * dy);
}

#endif
