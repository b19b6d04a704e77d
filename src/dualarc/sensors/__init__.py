"""Sensors: what the instruments on the aircraft deliver, from a truth record.

Submodules are imported where used, so ``import dualarc.sensors`` stays light:

* :mod:`dualarc.sensors.array`: geometry of any set of single-axis accelerometers rigidly
  mounted on the body (:class:`~dualarc.sensors.array.AccelerometerArray`), the thesis's
  dual-arc device (:func:`~dualarc.sensors.array.thesis_array`, Section 3.2, Appendix D) and
  the exact rigid-body measurement ``y_i = u_i . (f_cg + wdot x r_i + w x (w x r_i))``.
* :mod:`dualarc.sensors.geometry`: that measurement as a linear map: the ``(M, 12)`` design
  matrix in ``[f, wdot, rate products]`` and the rate products with their Jacobians (used by
  the observability analysis and by the array's rate estimator).
* :mod:`dualarc.sensors.errors`: accelerometer and rate-gyro error models (white noise, bias,
  bias slope, rate random walk, scale factor, misalignment, saturation, quantisation) and the
  named presets of the thesis (Sections 4.1, 4.4: Tables 4.7, 4.26, 4.30-4.32).
* :mod:`dualarc.sensors.log`: :class:`~dualarc.sensors.log.SensorLog`, the validated record of
  sensor outputs (simulated or real, CSV and ``.npz`` input/output, ``docs/sensor-log.md``).
* :mod:`dualarc.sensors.simulate`: :func:`~dualarc.sensors.simulate.measure`, which turns a
  :class:`~dualarc.trajectory.Trajectory` into a sensor log.

Units are SI inside (m/s^2, rad/s, rad); g and deg appear only in docstrings and in presets,
converted through :mod:`dualarc.units`.
"""
