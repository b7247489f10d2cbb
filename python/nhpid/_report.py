"""The reports of ``System.certify``, ``System.critical`` and ``System.sweep``."""

from typing import Any, Dict


class Report(Dict[str, Any]):
    """A command's JSON document as a dict (the same keys as ``nhpid COMMAND --json``), with
    the command's exit status: ``exit_code`` (``nhpid certify``: 0 certified, 1 violation,
    2 not applicable; the other commands 0) and ``meaning``, what that status means."""

    exit_code: int
    meaning: str

    def __init__(self, doc: Dict[str, Any], exit_code: int, meaning: str) -> None:
        super().__init__(doc)
        self.exit_code = exit_code
        self.meaning = meaning

    @property
    def verdict(self) -> Any:
        """The report's ``verdict`` entry (``certify``: ``"certified"``, ``"violation"`` or
        ``"not_applicable"``), ``None`` when it has none."""
        return self.get("verdict")

    def __repr__(self) -> str:
        return f"Report(exit_code={self.exit_code}, meaning={self.meaning!r}, keys={list(self)})"
