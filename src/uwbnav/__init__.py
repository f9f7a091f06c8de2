"""uwbnav: voice navigation for blind and low-vision walkers.

UWB ranges -> position fix -> D* Lite route -> spoken instruction. See README.md and docs/.
"""

__version__ = "0.1.0"
