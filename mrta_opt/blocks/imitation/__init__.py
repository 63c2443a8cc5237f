"""Imitation learning for the fire scenario: maximum margin planning, plain and clustered.

The modules follow the data flow: :mod:`.scenario` (instances), :mod:`.features` (``phi``),
:mod:`.dispatch` (the greedy policy), :mod:`.expert` (demonstrations), :mod:`.mmp` (the learner),
:mod:`.mission` (fire-model scores), :mod:`.variants` (the registered methods ``mmp`` and
``clustered-mmp``), :mod:`.train` (``python -m mrta_opt train-mmp``) and :mod:`.evaluation`
(the Table 4 and 5 analogues).
"""

from mrta_opt.blocks.imitation.scenario import FireModel as FireModel
from mrta_opt.blocks.imitation.scenario import fire_case as fire_case
from mrta_opt.blocks.imitation.scenario import fire_instance as fire_instance
