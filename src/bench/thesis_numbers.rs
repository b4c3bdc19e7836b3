//! The thesis's published measurements (SPEC section 4), in seconds, on a GeForce 8600M GT
//! (GPU) and a Core 2 Duo T7300 (CPU).

/// Objects of Table 6.2.
pub const TABLE_6_2_OBJECTS: [u32; 7] = [20, 40, 60, 80, 100, 111, 222];

/// Table 6.2: GPU seconds, 700x700, 1 light; rows depth 0..4, columns as the objects.
pub const TABLE_6_2: [[f64; 7]; 5] = [
    [0.566, 1.032, 1.489, 2.163, 2.461, 2.644, 5.260],
    [0.992, 1.762, 2.446, 3.453, 3.742, 4.011, 8.148],
    [1.393, 2.347, 3.207, 4.434, 4.797, 5.100, 10.567],
    [1.911, 3.025, 4.016, 5.412, 5.852, 6.206, 12.809],
    [2.749, 3.992, 5.119, 6.689, 7.233, 7.646, 15.305],
];

/// Spheres of Table 6.3.
pub const TABLE_6_3_OBJECTS: [u32; 4] = [20, 30, 40, 50];

/// Table 6.3: (CPU, GPU) seconds, 700x700, 3 lights, spheres only; rows as the objects,
/// columns depth 0..4.
pub const TABLE_6_3: [[(f64, f64); 5]; 4] = [
    [
        (6.00, 0.95),
        (10.10, 1.49),
        (10.80, 1.82),
        (11.00, 2.23),
        (11.00, 2.93),
    ],
    [
        (8.00, 1.27),
        (12.40, 1.92),
        (13.80, 2.32),
        (13.90, 2.74),
        (14.00, 3.62),
    ],
    [
        (10.10, 1.56),
        (17.70, 2.53),
        (20.50, 3.10),
        (21.40, 3.67),
        (21.50, 4.50),
    ],
    [
        (11.70, 1.84),
        (21.30, 3.03),
        (26.30, 3.95),
        (28.40, 4.92),
        (29.20, 6.25),
    ],
];

/// Appendix A: scene file (ours), GPU seconds.
pub const APPENDIX: [(&str, f64); 6] = [
    ("house0", 8.718),
    ("house1", 9.136),
    ("house2", 11.606),
    ("house3", 10.226),
    ("test", 13.702),
    ("time", 18.512),
];

/// Table 6.2's value for `objects` at `depth`, if the thesis measured it.
pub fn table_6_2(objects: u32, depth: u32) -> Option<f64> {
    let column = TABLE_6_2_OBJECTS.iter().position(|&o| o == objects)?;
    TABLE_6_2.get(depth as usize).map(|row| row[column])
}

/// Table 6.3's (CPU, GPU) for `objects` spheres at `depth`, if measured.
pub fn table_6_3(objects: u32, depth: u32) -> Option<(f64, f64)> {
    let row = TABLE_6_3_OBJECTS.iter().position(|&o| o == objects)?;
    TABLE_6_3[row].get(depth as usize).copied()
}
