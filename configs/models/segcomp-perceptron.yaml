# The values of the USF SegComp conversion code; the built-in profile segcomp-perceptron.
model: mirror
rows: 512
cols: 512
h_fov_deg: 51.65
v_fov_deg: 36.73
h_offset_deg: 0
v_offset_deg: 0
standoff_units: 830.3
range_unit_m: 0.0020236
h1_m: 0.030
h2_m: 0.055
l_m: -0.055
facet_slope_deg: 45
nod_angle_deg: 45
angle_step: pixels
range_bits: 12
