"""The package's command-line tools, each run as ``python -m skimmer.tools.<name>``:

- ``play``: drive an env by keyboard or watch a controller, in a window or as text;
- ``demo``: the take-off demo of ``make demo`` (a trained policy against the beetle's constant);
- ``planner``: the exact-state look-ahead reference controller (the benchmark's upper reference);
- ``catalog``: the env cards of ``docs/tasks.md``, generated from the core's registry;
- ``soak``: a long randomized stress run of the adapters (the short form is a test).

They build on the library (``skimmer.env``, ``vector``, ``controllers``, ``rollout``, …); nothing
in the library imports them.
"""
