"""Reproduction reports: a study's numbers beside the paper's, from sweep outputs."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from swarm_mj.reports.brutschy2012 import write_report as brutschy2012
from swarm_mj.reports.khaluf import write_report as khaluf
from swarm_mj.reports.pini2013 import write_report as pini2013

#: Study folder name (runs/<name>) -> report writer(study_dir, sweep_outputs, figures_dir) -> REPORT.md path.
REPORTS: dict[str, Callable[[Path, list[Path], Path], Path]] = {
    "brutschy2012": brutschy2012,
    "khaluf": khaluf,
    "pini2013": pini2013,
}
