%YAML:1.0
# interpslam synth: scen seed 1, 12s ex:ct.
Camera.fx: 707.37
Camera.fy: 737
Camera.cx: 310
Camera.cy: 18
Came: 0.0
Camerh: ¹241
Camera.height: 3000000000000000000000000000000000000000000000000007.37
Camera.cx: 310
Camera.cy: 187.5
CameBFAST: 7
