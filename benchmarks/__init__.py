"""diffdrive-gym's benchmarks, each figure printed beside a baseline measured in the same run.

    python scripts/benchmark.py [--quick] [--only drift --only batch] [--json out.json]
    python scripts/benchmark.py --list

One module per section (or pair of sections), registered in this order by importing
them here; :mod:`benchmarks.harness` holds the report, the timing helpers and the command
line. Sections:

- ``drift`` (:mod:`~benchmarks.drift`): the post's 10 s drift run, ``simulate()`` against
  the post's odeint method. Target >= 1000x.
- ``batch`` (:mod:`~benchmarks.batch`): the batched compiled core's robot-steps/s against
  plain numpy and the post's method. Target >= 300k/s at N = 1024.
- ``startup`` (:mod:`~benchmarks.startup`): fresh processes, empty and filled kernel
  cache: ``simulate()``, and ``gym.make("DiffDriveLine-v1")`` + reset + step. Targets:
  the env's cold start < 5 s, warm < 0.8 s.
- ``env``, ``vector`` (:mod:`~benchmarks.env`): single and vector env steps/s against
  Pendulum-v1, CartPoleVectorEnv and the bare core.
- ``threads`` (:mod:`~benchmarks.threads`): the vector env's step in 2 threads against the
  serial step (bitwise equal). Target at N = 1024: >= 1.8x on 2 cores.
- ``tasks`` (:mod:`~benchmarks.tasks`): the path task and the realism options against the
  line task at N = 1024.
- ``sb3``, ``memory`` (:mod:`~benchmarks.sb3`): the SB3 adapter's overhead, the env's memory.
- ``agents``, ``batched`` (:mod:`~benchmarks.agents`): each controller's act(obs); the
  agents on a vector env's batch against one agent per robot, PPO's compiled network
  against SB3's predict.
- ``training`` (:mod:`~benchmarks.training`): PPO training throughput of the shipped
  recipe (LQR residual) with the batched LQR against one Python LQR per env (the
  previous LQRResidual). Target >= 2x.
- ``integrators`` (:mod:`~benchmarks.integrators`): Lawson and exponential RK4 for the
  motor's electrical pole against classical RK4: accuracy against ``solve_ivp`` by
  substep count.
- ``export`` (:mod:`~benchmarks.export`): the exported C and ONNX against the numba core
  and ``PPOAgent.act``.
"""

from benchmarks import (  # noqa: F401 - importing a section's module registers it
    agents,
    batch,
    drift,
    env,
    export,
    harness,
    integrators,
    sb3,
    startup,
    tasks,
    threads,
    training,
)

ORDER = ("drift", "batch", "startup", "env", "vector", "threads", "tasks", "sb3", "memory",
         "agents", "batched", "training", "integrators", "export")
"""The order the sections run in (and ``--list`` shows them)."""
harness.order_sections(ORDER)
