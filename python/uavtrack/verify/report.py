"""The outcome of verification: a :class:`Check` per check, in a :class:`VerifyReport`."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any

__all__ = ["Check", "VerifyReport"]


@dataclass
class Check:
    """One verification check: its outcome, figures and the tolerance it was held to."""

    name: str
    passed: bool
    summary: str
    tolerance: str
    figures: dict[str, Any] = field(default_factory=dict)


@dataclass
class VerifyReport:
    """All checks of one policy."""

    source: str
    model: str
    checks: list[Check]

    @property
    def passed(self) -> bool:
        """Whether every check passed."""
        return all(c.passed for c in self.checks)

    @property
    def failed(self) -> list[str]:
        """Names of the failed checks."""
        return [c.name for c in self.checks if not c.passed]

    def to_json(self) -> str:
        """The report as JSON."""
        return json.dumps(
            {
                "source": self.source,
                "model": self.model,
                "passed": self.passed,
                "checks": [asdict(c) for c in self.checks],
            },
            indent=2,
            default=float,
        )

    def table(self) -> str:
        """A readable summary table."""
        w = max(len(c.name) for c in self.checks)
        lines = [f"verify {self.source} ({self.model} policy)"]
        for c in self.checks:
            lines.append(f"  {'PASS' if c.passed else 'FAIL'}  {c.name:<{w}}  {c.summary}")
            lines.append(f"  {'':4}  {'':<{w}}  tolerance: {c.tolerance}")
        lines.append("all checks passed" if self.passed else f"FAILED: {', '.join(self.failed)}")
        return "\n".join(lines)
