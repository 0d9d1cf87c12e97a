%YAML:1.0
# interpslam synth: scenario slow-pan, seed 1, 640x480, 150 frames, rate 0.008 rad/frame.
# Rendered pinhole camera without distortion; ground truth is exact.
Camera.fx: 525
Camera.fy: 525
Camera.cx: 319.5
Camera.cy: 239.5
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.k3: 0.0
Camera.width: 640
Camera.height: 480
Camera.fps: 30.0
Camera.bf: 40
Camera.RGB: 1
ThDepth: 40.0
DepthMapFactor: 5000.0
ORBextractor.nFeatures: 1000
ORBextractor.scaleFactor: 1.2
ORBextractor.nLevels: 8
ORBextractor.iniThFAST: 20
ORBextractor.minThFAST: 7
