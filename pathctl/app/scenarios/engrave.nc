%
(pathctl: a part to engrave, 3-axis, mm)
G21 G90 G17 G94
G0 X0 Y0 Z0
G3 X0 Y0 Z-1 I0 J5 F300 (a helix down into the part, r = 5)
G3 X0 Y0 Z-2 I0 J5
G1 X40 F600
G3 X60 Y20 I0 J20 (a quarter circle, r = 20)
G1 Y40
G3 X40 Y60 R20
G1 X0
G3 X-20 Y40 I0 J-20
G1 Y20
G3 X0 Y0 I20 J0
M30
%
