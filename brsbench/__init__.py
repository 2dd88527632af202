"""brsbench: synthetic vibration datasets of bearing-rotor systems with ball defects, and a
benchmark of the classifiers that detect and size those defects.

The top-level folders of the repository are the sub-packages: ``generator/`` is
``brsbench.generator`` (the simulator), ``datasets/`` is ``brsbench.datasets``, ``models/`` is
``brsbench.models`` and ``conf/`` is ``brsbench.conf`` (the Hydra configs).
"""

__version__ = "0.3.0"
