# rangenav scanner model (keys: camera/ModelConfig.hpp)
model: mirror
profile: segcomp-perceptron
rows: 512
cols: 512
h_fov_deg: 51.649999999999999
v_fov_deg: 36.730000000000004
h_offset_deg: 0
v_offset_deg: 0
standoff_units: 830.29999999999995
range_unit_m: 0.0020236
h1_m: 0.029999999999999999
h2_m: 0.055
l_m: -0.055
facet_slope_deg: 45
nod_angle_deg: 45
angle_step: pixels
range_bits: 12
