"""Stage 6 of the walk: the MuJoCo closed loop (model generation, simulation, video).

MuJoCo picks its OpenGL backend when it is first imported; headless offscreen
rendering needs EGL (or OSMesa), so this package asks for EGL unless the user
chose a backend (``MUJOCO_GL``) or imported MuJoCo before.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from zmpwalk.simulation.video import gl_backend_problem

gl_backend_problem()  # an unknown MUJOCO_GL: MuJoCo imports without rendering; the run says why
