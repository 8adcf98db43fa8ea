"""What the scripts share: turning bad input into one clear line and exit code 2."""

import sys
from collections.abc import Callable

from kernel_drake.arm import ArmModelError
from kernel_drake.config import ConfigError
from kernel_drake.sensibility import SingularConfigurationError

# Errors that mean "the input cannot be run", each with a message naming file, field and reason
# (ConfigError covers ScenarioError).
INPUT_ERRORS = (ConfigError, ArmModelError, SingularConfigurationError)
EXIT_BAD_INPUT = 2
EXIT_RUN_FAILED = 3  # the run started but blew up or failed; its logs up to then are kept


def run_guarded(prog: str, body: Callable[[], int]) -> int:
    """Run `body()`; on an input error print `prog: <message>` (one line) and return 2."""
    try:
        return body()
    except INPUT_ERRORS as error:
        print(f"{prog}: {' '.join(str(error).split())}", file=sys.stderr)
        return EXIT_BAD_INPUT
