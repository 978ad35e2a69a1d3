# The "true" camera of the example calibration data set (rangenav simulate-calibration --truth).
# A Perceptron 5000 whose scan mode differs a little from the paper's calibration
# (perceptron5000-paper): the calibration starts from that profile and has to find these values.
model: mirror
profile: perceptron5000-paper
h_fov_deg: 60.62
v_fov_deg: 37.91
h_offset_deg: -3.62
v_offset_deg: -1.21
standoff_units: 651.4
range_unit_m: 0.0020712
