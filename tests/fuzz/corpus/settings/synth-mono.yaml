%YAML:1.0
# interpslam synth: scenario street-turns, seed 1, 1241x376, 400 frames, rate 0.15 rad/frame.
# Rendered pinhole camera without distortion; ground truth is exact.
Camera.fx: 707.37
Camera.fy: 707.37
Camera.cx: 620
Camera.cy: 187.5
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.k3: 0.0
Camera.width: 1241
Camera.height: 376
Camera.fps: 10.0
Camera.bf: 381.9798
Camera.RGB: 1
ThDepth: 35.0
ORBextractor.nFeatures: 2000
ORBextractor.scaleFactor: 1.2
ORBextractor.nLevels: 8
ORBextractor.iniThFAST: 20
ORBextractor.minThFAST: 7
