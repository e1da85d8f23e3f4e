"""``python -m psvf.physics``: writes the MJCF models from the configs (see :mod:`psvf.physics.mjcf`)."""
from .mjcf import main

raise SystemExit(main())
