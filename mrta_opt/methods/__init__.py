"""The registered methods, one module each, and :func:`solve`, the one entry point that checks
every answer (:mod:`.registry`)."""

from mrta_opt.methods.registry import METHODS as METHODS
from mrta_opt.methods.registry import available_methods as available_methods
from mrta_opt.methods.registry import check_result as check_result
from mrta_opt.methods.registry import get_method as get_method
from mrta_opt.methods.registry import register as register
from mrta_opt.methods.registry import solve as solve
