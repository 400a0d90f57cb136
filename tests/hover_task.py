"""The throwaway task ``hover`` of tests/test_add_a_task.py, as docs/architecture.md's "Adding a
task" makes it: its three files (the edits of a copy of ``src/env/tasks/skim.rs``, its TOML, the
registration line) and what the registry must then say about it."""

from __future__ import annotations

import re

ID = "skimmer/Hover-v1"

# Step 1 of the recipe, literally: copy src/env/tasks/skim.rs, rename the struct, then edit what
# the recipe lists (keys, NAME/ID/TOML, METRICS, DOC, validate_keys, outcome). Each edit is
# (old, new) on the copy, "…" in old standing for any text between its two ends; an old text
# that is not there once means skim.rs (the recipe's example) has moved, and the test says so.
HOVER_EDITS: list[tuple[str, str]] = [
    (
        "//! `skimmer/Skim-v1`: go far along the water without breaking the meniscus.",
        "//! `skimmer/Hover-v1`: hold the claw near y = 0, the meniscus top, without breaking it.",
    ),
    ("check_non_negative, success_rate, Aggregate,", "check_non_negative, Aggregate,"),
    (
        "/// `[skim]`: go far along the water without breaking the meniscus. The keys' meanings are in\n"
        "/// envs/skim.toml.",
        "/// `[hover]`: hold the claw near y = 0. The keys' meanings are in envs/hover.toml.",
    ),
    ("pub struct Skim {", "pub struct Hover {"),
    (
        "    pub break_penalty: f64,\n    pub energy_cost: f64,\n",
        "    pub height_cost: f64,\n    pub energy_cost: f64,\n    pub break_penalty: f64,\n",
    ),
    ("impl Task for Skim {", "impl Task for Hover {"),
    ('const NAME: &\'static str = "skim";', 'const NAME: &\'static str = "hover";'),
    ('const ID: &\'static str = "skimmer/Skim-v1";', 'const ID: &\'static str = "skimmer/Hover-v1";'),
    ('envs/skim.toml");', 'envs/hover.toml");'),
    ("    const SURVIVAL_IS_SUCCESS: bool = true;\n", ""),  # reaching the horizon is no success
    (
        '        success_rate("episodes that reached the horizon without breaking the meniscus"),\n',
        """        Metric::new(
            "return_median",
            "ret",
            Aggregate::Median,
            "",
            "median episode return: the squared height and the effort it cost",
        )
        .headline(),
""",
    ),
    (
        "        SPEED.headline(),\n…        .scaled(None, 1e3),\n",
        """        Metric::new("effort_mean", "effort", Aggregate::Mean, "m g / f", "wing effort over the episode"),
""",
    ),
    (
        """skimmer/Skim-v1: go far along the water without breaking the meniscus.

Action space: as Takeoff-v1 (Box(-1, 1, (2,), float32) mapped to q and p) with q in [0, 4],
p in [0, 2] (the body-angle range) and force_max = 9.""",
        """skimmer/Hover-v1: hold the claw near y = 0, the meniscus top, without breaking it.

Action space: as Skim-v1 (Box(-1, 1, (2,), float32) mapped to q in [0, 4] and p in [0, 2])
with force_max = 9.""",
    ),
    (
        """Rewards per wingbeat: dx / (c_min/f) - energy_cost * effort (the first term is the wingbeat's
mean speed in units of c_min); a meniscus break costs break_penalty (50).""",
        """Rewards per wingbeat: -height_cost * min(|y| / H, 1e6)^2 - energy_cost * effort, y at the
wingbeat's end; a meniscus break costs break_penalty (50).""",
    ),
    (
        """truncated after horizon (200) wingbeats
(info[\\"success\\"] is then true) or on an integrator budget overrun.""",
        """truncated after horizon (100) wingbeats or
on an integrator budget overrun.""",
    ),
    (
        """        check_non_negative("break_penalty", self.break_penalty)?;
        check_non_negative("energy_cost", self.energy_cost)
""",
        """        check_non_negative("height_cost", self.height_cost)?;
        check_non_negative("energy_cost", self.energy_cost)?;
        check_non_negative("break_penalty", self.break_penalty)
""",
    ),
    (
        "        let mut reward = b.dx / (b.scales.c_min * b.scales.period) - self.energy_cost * b.effort;\n",
        """        // |y| / H, bounded before it is squared: finite for every restorable state.
        let u = (b.y / b.scales.h).abs().min(1e6);
        let mut reward = -self.height_cost * u * u - self.energy_cost * b.effort;
""",
    ),
]


def hover_rs(skim: str) -> str:
    """``src/env/tasks/hover.rs``: the copy of ``skim`` (skim.rs's text) with :data:`HOVER_EDITS`,
    then without skim's ``SPEED`` constant, which the new task does not use."""
    for old, new in HOVER_EDITS:
        pattern = re.compile(".*?".join(re.escape(part) for part in old.split("…")), re.DOTALL)
        assert len(pattern.findall(skim)) == 1, f"src/env/tasks/skim.rs no longer has, once: {old!r}"
        skim = pattern.sub(lambda _: new, skim)
    head, rest = skim.split("/// The mean forward speed of an episode.\n", 1)
    return head + rest.split(");\n\n", 1)[1]


HOVER_TOML = """\
# skimmer/Hover-v1: hold the claw near y = 0, the meniscus top, without breaking it.
# Keys under [physics] override envs/beetle.toml.
task = "hover"

[physics]
n_legs = 4

[solver]
rtol = 1e-6

[action]
q_min = 0.0
q_max = 4.0
p_min = 0.0
p_max = 2.0             # body-angle range: thrust at most twice the lift
force_max = 9.0

[hover]
horizon = 100           # wingbeats before truncation
height_cost = 1.0       # reward lost per wingbeat per (y / H)^2 at the wingbeat's end
energy_cost = 0.02      # reward lost per unit of wing effort (impulse in m g / f)
break_penalty = 50.0    # reward lost when the meniscus breaks (ends the episode)
start_y = [0.0, 0.05]   # initial y = rest height + H * U(a, b)
start_ydot = [0.0, 0.0] # initial ydot = 2 pi f H * U(a, b)
start_xdot = [0.0, 0.0] # initial xdot = c_min * U(a, b)
"""

HOVER_KEYS = ["horizon", "height_cost", "energy_cost", "break_penalty", "start_y", "start_ydot", "start_xdot"]
HOVER_METRICS = ["return_median", "break_rate", "effort_mean", "return_mean"]

TASKS_LINE = "tasks! { takeoff::Takeoff, skim::Skim }"
"""The registration line as the recipe quotes it (step 3)."""

RECIPE_FILES = {"src/env/tasks/hover.rs", "envs/hover.toml", "src/env/tasks/mod.rs"}
