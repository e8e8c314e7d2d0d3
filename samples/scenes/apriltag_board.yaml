# The AprilTag grid of sample scene 3 (docs/formats.md, "Calibration target"): 4 x 5 tag36h11 tags, ids 0-19,
# 4 cm black squares with 12 mm white gaps, drawn with a 2 cm white margin (0.288 m x 0.236 m in all).
format_version: 1
type: apriltag_grid
rows: 4
cols: 5
tag_size_m: 0.04
tag_spacing_m: 0.012
family: tag36h11
first_id: 0
margin_m: 0.02
