"""One way to name a map, for every command that takes one (``plan``, ``demo``, ``simulate``, ``view``, ``replay``).

A map is given as any of:

* a bundled map's name: ``lab``, ``clinic``, ``office`` (``maps/<name>/``);
* a map file: a ROS map_server ``.yaml``, a ``.txt`` grid or a ``layout.yaml``;
* a folder holding one: ``maps/lab`` (its ``lab.yaml``, see :func:`~uwbnav.planning.mapfile.map_in_folder`).

A file or folder that exists wins over a bundled name. Anything else is a
:class:`~uwbnav.errors.MapError` (exit 2) naming the option, the value and the forms accepted.
"""

from __future__ import annotations

from pathlib import Path

from uwbnav.errors import MapError

#: What ``--help`` says a map argument accepts.
MAP_HELP = (
    "a bundled map name (lab, clinic, office), a map YAML, .txt grid or layout.yaml, or a folder holding one"
)


def resolve_map(text: str | Path, option: str = "--map") -> Path:
    """The map file ``text`` names (checked to exist; its content is checked by ``load_map``).

    ``option`` names the argument in the error (empty for a positional one).
    """
    from uwbnav.planning.mapfile import bundled_map, bundled_map_names, map_in_folder

    where = f"{option} {text}" if option else str(text)
    p = Path(text)
    if p.is_file():
        return p
    if p.is_dir():
        found = map_in_folder(p)
        if found is None:
            raise MapError(f"{where}: no map YAML, .txt grid or layout.yaml in this folder")
        return found
    if str(text) in bundled_map_names():
        return bundled_map(str(text))
    bundled = ", ".join(bundled_map_names()) or "none here"
    raise MapError(
        f"{where}: map file not found (give a bundled map: {bundled}; a map YAML, .txt grid "
        "or layout.yaml; or a folder holding one)"
    )
