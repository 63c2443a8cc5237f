"""Genetic algorithms of the paper: one robot's route per cluster (section 3.3), and the
non-clustering GA over the whole instance (section 4), sharing :mod:`.operators`."""

from mrta_opt.blocks.ga.clustered import GAParams as GAParams
from mrta_opt.blocks.ga.clustered import RouteGAResult as RouteGAResult
from mrta_opt.blocks.ga.clustered import solve_route as solve_route
