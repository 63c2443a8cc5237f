"""What every command of mrta_opt shares: the exit statuses and a parser whose errors are one line.

Exit status: 0 success; 1 an infeasible solution or a false claim in it (evaluate), or no
solution found; 2 bad input (one line on stderr naming the field and the value, no output file
written); 3 a method's answer failed the independent check (a bug; nothing written); 130
interrupted by Ctrl-C or SIGTERM (docs/RELIABILITY.md).
"""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["EXIT_BAD_INPUT", "EXIT_CHECK_FAILED", "EXIT_INFEASIBLE", "EXIT_INTERRUPTED", "EXIT_OK",
           "Parser"]

EXIT_OK, EXIT_INFEASIBLE, EXIT_BAD_INPUT, EXIT_CHECK_FAILED = 0, 1, 2, 3
#: The shell's convention for a run ended by SIGINT (128 + 2); SIGTERM gets the same.
EXIT_INTERRUPTED = 130


class Parser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose errors are one line and exit 2, no usage dump."""

    def error(self, message: str) -> Any:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")
