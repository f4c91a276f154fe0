"""Sensor models of the ``realistic`` condition (DESIGN §8), pure numpy on rendered arrays.

* :mod:`.camera`: the camera mount's per-seed pose and focal length, the calibration error.
* :mod:`.depth`: an active-stereo depth camera (RealSense D435 class).
* :mod:`.rgb`: sensor noise, exposure and white balance; the per-seed lights.
* :mod:`.detector`: an open-vocabulary detector fed by the renderer's segments.
* :mod:`.noise`: fast table-lookup Gaussian noise for whole images.

:mod:`.rig` draws one seed's parameters of all four; the simulator applies them.
"""
