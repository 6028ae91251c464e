"""Task files for ``swarm-mj plan``: one TOML file is one set of time-constrained tasks and a swarm.

```toml
swarm_size = 400
[[task]]
name = "T1"     # optional (default T1, T2, ... in file order)
size = 1000     # parts
deadline = 30   # time units from the start
mu = 2.0        # mean time per part, time units
sigma = 0.2     # standard deviation of the time per part, time units
[monte_carlo]   # optional: the settings of ``swarm-mj plan FILE --monte-carlo``
repetitions = 500
seed = 1
surplus = "idle"
```

Tasks may come in any order: priority follows the deadline. As in ``swarm_mj.config``, unknown
keys are errors (with the nearest valid key), and every error names the task (``task.2.sigma``
and its name), the value and what is allowed; ``PlanError`` carries the message a user sees.
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator, model_validator

from swarm_mj.planner import Plan, optimal_robots, plan, success_probability
from swarm_mj.schema import model_at, read_toml

#: largest task size: Eq. 8 searches k = 1..S_i
MAX_SIZE = 10_000_000
MAX_SWARM = 10_000_000
MAX_REPETITIONS = 100_000
#: N_i^opt above this is an error (no finite swarm is expected to do the task)
MAX_ROBOTS = 10**12


class PlanError(ValueError):
    """A task file that cannot be planned; the message says which task, which key, what is allowed."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")

    @field_validator("*", mode="before")
    @classmethod
    def _no_bools(cls, value: Any, info: ValidationInfo) -> Any:
        """TOML's true/false are no numbers (pydantic would read them as 1 and 0)."""
        if isinstance(value, bool) and cls.model_fields[info.field_name].annotation in (int, float):
            raise ValueError("must be a number, not true/false")
        return value


class TaskSpec(_Strict):
    """One task: its size, soft deadline and the single-robot part time N(mu, sigma)."""

    name: str | None = Field(None, description="a label (default: T1, T2, ... in file order)")
    size: int = Field(ge=1, le=MAX_SIZE, description=f"an integer 1..{MAX_SIZE}: parts")
    deadline: float = Field(gt=0, allow_inf_nan=False, description="a number > 0: time units from the start")
    mu: float = Field(gt=0, allow_inf_nan=False, description="a number > 0: mean time per part")
    sigma: float = Field(
        ge=0, allow_inf_nan=False, description="a number >= 0: standard deviation of the time per part"
    )

    @field_validator("name", mode="before")
    @classmethod
    def _text(cls, value: Any) -> Any:
        if value is not None and (not isinstance(value, str) or not value.strip()):
            raise ValueError("must be a non-empty string")
        return value

    @model_validator(mode="after")
    def _feasible(self) -> TaskSpec:
        n_opt, _ = optimal_robots(self.size, self.deadline, self.mu, self.sigma)
        if not n_opt <= MAX_ROBOTS:
            p1 = float(success_probability(1, self.deadline, self.mu, self.sigma))
            raise ValueError(
                f"deadline = {self.deadline:g} is too short for size = {self.size} parts of mu = {self.mu:g}, "
                f"sigma = {self.sigma:g}: Pr(one part within the deadline) = {p1:.3g}, so more than "
                f"{MAX_ROBOTS:.0e} robots would be needed; allowed: a deadline that a robot can meet"
            )
        return self


class MonteCarloSpec(_Strict):
    """Settings of the Monte-Carlo check (``swarm_mj.plan_montecarlo``)."""

    repetitions: int = Field(500, ge=1, le=MAX_REPETITIONS, description=f"an integer 1..{MAX_REPETITIONS}")
    seed: int = Field(0, ge=0, description="an integer >= 0")
    surplus: Literal["idle", "work"] = Field(
        "idle", description='"idle" (robots beyond the plan stay idle) or "work" (every robot draws a task)'
    )


class PlanFile(_Strict):
    """A task file: the swarm size, the tasks (any order), optional Monte-Carlo settings."""

    swarm_size: int = Field(ge=1, le=MAX_SWARM, description=f"an integer 1..{MAX_SWARM}: robots")
    task: list[TaskSpec] = Field(min_length=1, description="one [[task]] table per task")
    monte_carlo: MonteCarloSpec = MonteCarloSpec()

    @model_validator(mode="after")
    def _unique_names(self) -> PlanFile:
        seen: dict[str, int] = {}
        for i, name in enumerate(self.names):
            if name in seen:
                raise ValueError(f"task.{i}.name = {name!r} repeats the name of task.{seen[name]}; names must differ")
            seen[name] = i
        return self

    @property
    def names(self) -> list[str]:
        """The tasks' names in file order (T1, T2, ... where none is given)."""
        return [t.name if t.name is not None else f"T{i + 1}" for i, t in enumerate(self.task)]

    def plan(self) -> Plan:
        """The allocation plan of these tasks (``swarm_mj.planner.plan``)."""
        t = self.task
        return plan(
            [x.size for x in t], [x.deadline for x in t], [x.mu for x in t], [x.sigma for x in t], self.swarm_size
        )


def _where(loc: tuple, data: dict) -> str:
    """``task.2.sigma (task 'T3')``: the dotted key and, for a task, its name if the file gives one."""
    key = ".".join(str(p) for p in loc) or "(top level)"
    if len(loc) >= 2 and loc[0] == "task" and isinstance(loc[1], int):
        tasks = data.get("task")
        entry = tasks[loc[1]] if isinstance(tasks, list) and loc[1] < len(tasks) else None
        if isinstance(entry, dict) and isinstance(entry.get("name"), str) and loc[2:] != ("name",):
            key += f" (task {entry['name']!r})"
    return key


def format_validation_error(exc: ValidationError, data: dict) -> str:
    """One line per error: the key (and task name), what is wrong, the value, what is allowed."""
    lines = []
    for err in exc.errors():
        loc = tuple(err["loc"])
        if not loc:  # a check across keys: its message names them
            lines.append(err["msg"].removeprefix("Value error, "))
            continue
        key = _where(loc, data)
        model = model_at(PlanFile, loc)
        fields = getattr(model, "model_fields", {}) if model is not None else {}
        if err["type"] == "extra_forbidden":
            close = difflib.get_close_matches(str(loc[-1]), list(fields), n=1)
            hint = f"; did you mean {'.'.join(str(p) for p in loc[:-1] + (close[0],))!r}?" if close else ""
            lines.append(f"{key}: unknown key{hint} (allowed here: {', '.join(fields)})")
        elif err["type"] == "missing":
            field = fields.get(str(loc[-1]))
            need = f": {field.description}" if field is not None and field.description else ""
            lines.append(f"{key}: missing; required{need}")
        else:
            msg = err["msg"].removeprefix("Value error, ")
            value = err.get("input")
            shown = "" if isinstance(value, dict) else f" (got {value!r})"
            field = fields.get(str(loc[-1]))
            allowed = f"; allowed: {field.description}" if field is not None and field.description else ""
            lines.append(f"{key}: {msg}{shown}{allowed}")
    return "invalid task file:\n  " + "\n  ".join(lines)


def validate_plan_file(data: dict) -> PlanFile:
    """Validate raw task-file data; PlanError with every problem found."""
    try:
        return PlanFile.model_validate(data)
    except ValidationError as exc:
        raise PlanError(format_validation_error(exc, data)) from None


def load_plan_file(path: Path | str) -> PlanFile:
    """Read and validate a task file; PlanError if it is missing, not TOML or invalid."""
    return validate_plan_file(read_toml(Path(path), "task file", PlanError))


def monte_carlo_settings(
    tasks: PlanFile,
    repetitions: str | None,
    seed: str | None = None,
    surplus: str | None = None,
    figure: Path | None = None,
) -> MonteCarloSpec | None:
    """The Monte-Carlo to run: the file's ``[monte_carlo]`` with command-line options over it.

    Args:
        tasks: the validated task file.
        repetitions: ``--monte-carlo``'s value: None (no Monte-Carlo), "file" (the file's), or a number.
        seed, surplus: ``--seed`` and ``--surplus``, None to keep the file's.
        figure: ``--figure``: a PNG to write, whose folder must exist.

    Returns:
        The settings, or None when no Monte-Carlo is asked for.

    Raises:
        PlanError: naming the option, its value and what is allowed.
    """
    if repetitions is None:
        given = [opt for opt, v in (("--seed", seed), ("--surplus", surplus), ("--figure", figure)) if v is not None]
        if given:
            raise PlanError(f"{', '.join(given)} apply to the Monte-Carlo: add --monte-carlo [REPS]")
        return None
    settings = tasks.monte_carlo.model_dump()
    options = {"repetitions": ("--monte-carlo", repetitions), "seed": ("--seed", seed)}
    for key, (option, text) in options.items():
        if text is None or (key == "repetitions" and text == "file"):
            continue
        try:
            settings[key] = int(text)
        except ValueError:
            raise PlanError(
                f"{option} {text!r}: not an integer; allowed: {MonteCarloSpec.model_fields[key].description}"
            ) from None
    if surplus is not None:
        settings["surplus"] = surplus
    try:
        spec = MonteCarloSpec.model_validate(settings)
    except ValidationError as exc:
        names = {"repetitions": "--monte-carlo", "seed": "--seed", "surplus": "--surplus"}
        err = exc.errors()[0]
        key = str(err["loc"][0])
        raise PlanError(
            f"{names[key]} {err['input']!r}: {err['msg']}; allowed: {MonteCarloSpec.model_fields[key].description}"
        ) from None
    if figure is not None and (figure.is_dir() or not figure.parent.is_dir()):
        what = "is a folder" if figure.is_dir() else f"is in {figure.parent}, which is not a folder"
        raise PlanError(f"--figure {figure}: {what}; allowed: a PNG file path in an existing folder")
    return spec


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    """Aligned text rows: the first column left, the others right."""
    table = [header, *rows]
    widths = [max(len(r[c]) for r in table) for c in range(len(header))]
    return [
        "  ".join(v.ljust(w) if c == 0 else v.rjust(w) for c, (v, w) in enumerate(zip(r, widths, strict=True)))
        for r in table
    ]


def format_plan(plan: Plan, names: list[str], swarm_label: str = "") -> str:
    """The plan as text: periods (Eq. 1), N_opt (Eq. 8) and Eq. 7, robots per period (Eqs. 9-12), matrices (Eq. 13)."""
    periods = [f"pi_{j + 1}" for j in range(len(plan.periods))]
    lines = [
        f"{len(names)} tasks, swarm of {plan.swarm_size} robots{swarm_label}",
        "periods (Eq. 1): " + ", ".join(f"{p} = {t:g}" for p, t in zip(periods, plan.periods, strict=True)),
        "",
        "optimal robots per task (Eqs. 4-8):",
    ]
    rows = [
        [n, str(s), f"{d:g}", f"{u:g}", f"{g:g}", str(k), str(o)]
        for n, s, d, u, g, k, o in zip(
            names, plan.size, plan.deadline, plan.mu, plan.sigma, plan.k_opt, plan.n_opt, strict=True
        )
    ]
    lines += _table(["task", "size", "deadline", "mu", "sigma", "k", "N_opt"], rows)
    need = plan.active @ plan.n_opt
    verdict = "met" if plan.fits.all() else "not met in " + ", ".join(np.array(periods)[~plan.fits])
    lines += [
        "",
        f"swarm size (Eq. 7): N_opt of the active tasks per period {need.tolist()} <= {plan.swarm_size}: {verdict}",
        "",
        "robots per task and period, N_i(pi_j) (Eqs. 9-12):",
    ]
    rows = [
        [n, *(str(r) if a else "-" for r, a in zip(plan.robots[i], plan.active[:, i], strict=True))]
        for i, n in enumerate(names)
    ]
    rows.append(["all", *(f"{r}/{plan.swarm_size}" for r in plan.robots.sum(axis=0))])
    lines += _table(["task", *periods], rows)
    if (plan.lack_at_deadline > 0).any():
        owed = [f"{n} {a:g}" for n, a in zip(names, plan.lack_at_deadline, strict=True) if a > 0]
        lines.append("lack still owed at the deadline (robot-time units): " + ", ".join(owed))
    lines += ["", "allocation probabilities P_i(pi_j) (Eq. 13; each period divides by its active tasks' robots):"]
    totals = (plan.robots * plan.active.T).sum(axis=0)
    rows = [
        [p, *(f"{r}/{totals[j]}" if a and r else "0" for r, a in zip(plan.robots[:, j], plan.active[j], strict=True))]
        for j, p in enumerate(periods)
    ]
    lines += _table(["period", *names], rows)
    return "\n".join(lines)


__all__ = [
    "PlanError",
    "PlanFile",
    "TaskSpec",
    "MonteCarloSpec",
    "load_plan_file",
    "validate_plan_file",
    "format_plan",
    "monte_carlo_settings",
]
