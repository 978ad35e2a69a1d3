# rangenav scanner model (keys: camera/ModelConfig.hpp)
model: mirror
profile: perceptron5000-paper
rows: 512
cols: 512
h_fov_deg: 61.030000000000001
v_fov_deg: 37.68
h_offset_deg: -3.8900000000000001
v_offset_deg: -1.05
standoff_units: 656
range_unit_m: 0.0020644000000000001
h1_m: 0.029999999999999999
h2_m: 0.055
l_m: -0.055
facet_slope_deg: 45
nod_angle_deg: 45
angle_step: intervals
range_bits: 12
