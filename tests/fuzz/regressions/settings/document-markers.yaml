%YAML:1.0
# interpslam óynth: sdistortioexact.
--------pslam óynth: sdistortioexact.
----QQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQQ---------------------------------------------------------------------------Camera.fxÿÿÿÿÿÿÿÿmera.fy: 048
Camera.c-:ST: 8
