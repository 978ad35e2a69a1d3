# The paper's calibration (its section 2.3.3); the built-in profile perceptron5000-paper.
model: mirror
rows: 512
cols: 512
h_fov_deg: 61.03
v_fov_deg: 37.68
h_offset_deg: -3.89
v_offset_deg: -1.05
standoff_units: 656.0
range_unit_m: 0.0020644
h1_m: 0.030
h2_m: 0.055
l_m: -0.055
facet_slope_deg: 45
nod_angle_deg: 45
angle_step: intervals
range_bits: 12
