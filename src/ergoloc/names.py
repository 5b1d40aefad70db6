"""The names of the fixed choices every layer shares, importable without numpy.

Each tuple is the one list of its choices: the factories and registries of
the layers above check names against it, scenario files are validated
against it and the command line offers it (as the enums of
:mod:`ergoloc.experiments.choices`).  The few fixed numbers two layers
share (:data:`MAX_FRAMES`) live here too.  This module imports nothing.

Recommended import::

    from ergoloc.names import DYNAMICS, LEARNERS
"""

#: Robot models of :func:`ergoloc.dynamics.make_dynamics`.
DYNAMICS = ("single_integrator", "double_integrator", "unicycle")
#: Measurement-model learners of :func:`ergoloc.models.make_model`.
LEARNERS = ("svm", "gp", "kernel")
#: Modes of :class:`ergoloc.world.sensor.ContactSensor`.
SENSOR_MODES = ("overlap", "collision")
#: Robot backends that simulate the world.
SIMULATED_BACKENDS = ("kinematic", "mujoco")
#: Robot backends that drive real hardware.
HARDWARE_BACKENDS = ("sphero", "ros")
#: Every ``[robot] backend`` of a scenario.
BACKENDS = SIMULATED_BACKENDS + HARDWARE_BACKENDS
#: Baseline controllers of :func:`ergoloc.baselines.make_baseline`.
BASELINES = ("eer", "random", "lawnmower")
#: Most frames of a run: the snapshots a stage records and an animation accepts.
MAX_FRAMES = 60
