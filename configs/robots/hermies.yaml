# A HERMIES-III-like robot (paper Fig. 3): a disc that turns in place, the range camera high on a
# mast, tilted down, so its ground footprint begins about 1.45 m ahead of the robot centre
# (R_blind, computed from the model's FOV, the mount and the standoff). Units in the key names.
radius_m: 0.4
speed_m_s: 0.3
turn_rate_deg_s: 30
height_m: 1.0          # top of the height band: obstacles below this collide
band_z_min_m: 0.1      # lower bumps count as floor
mount_height_m: 1.5
mount_forward_m: 0.2
tilt_deg: 30
# The paper's calibration with a reduced navigation image (same FOV, 160 x 128 pixels) to keep
# the loop fast; see docs/navigation.md.
model: perceptron5000-paper
image_rows: 128
image_cols: 160
fuse_range_m: 3.6      # beams longer than this carve free space only (floor sampling stays dense)
scan_interval_m: 0.5   # optimistic / conservative planners image after this much driving
noise_m: 0.002
