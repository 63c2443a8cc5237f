"""mrta_opt: multi-robot task allocation by clustering (Janati et al.), with exact baselines.

The data flows one way: ``Instance -> cluster -> assign -> per-cluster solve -> Solution ->
Result -> report``; the exact MILPs and the OR-Tools reference return the same ``Result``.
"""

from .errors import CheckFailedError as CheckFailedError
from .errors import InfeasibleInstanceError as InfeasibleInstanceError
from .errors import InputError as InputError
from .generate import PAPER_CASES as PAPER_CASES
from .generate import paper_case as paper_case
from .generate import uniform as uniform
from .instance import Instance as Instance
from .io import read_instance as read_instance
from .io import read_solution as read_solution
from .io import write_instance as write_instance
from .io import write_solution as write_solution
from .methods import available_methods as available_methods
from .methods import solve as solve
from .result import Result as Result
from .solution import Evaluation as Evaluation
from .solution import Solution as Solution
from .solution import evaluate as evaluate
from .status import Status as Status

__version__ = "0.1.0"
