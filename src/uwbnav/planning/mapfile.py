"""Map files: ROS map_server YAML + PGM/PNG, the plain-text grid, and the ``.nav.yaml`` sidecar.

Formats are documented in maps/README.md. Every problem raises :class:`~uwbnav.errors.MapError`
naming the file and the field, so an admin can fix the file without reading code.
"""

from __future__ import annotations

import io
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from uwbnav.anchors import MAX_COORD_M, Anchor
from uwbnav.anchors import parse_anchors as _parse_anchors
from uwbnav.errors import AnchorError, MapError
from uwbnav.planning.navmap import Destination, NavMap

SIDECAR_SUFFIX = ".nav.yaml"

# Bounds on what a map may be (maps/README.md). A map outside them is a typo or the wrong file,
# and accepting it gives plausible-looking nonsense (a 78,502 km route) or eats the Pi's memory.
#: Metres per cell. Finer than 1 cm is no real floor plan; coarser than 0.5 m cannot show a
#: 0.9 m doorway as more than one cell, so the walker's clearance cannot be planned.
MIN_RESOLUTION_M = 0.01
MAX_RESOLUTION_M = 0.5
#: Cells in the grid: 16 M is a 400 x 400 m floor at 0.1 m (the planner's arrays then take
#: ~1 GB; the bundled 40 m clinic has 160 k cells).
MAX_CELLS = 16_000_000
#: Width or height of the map in metres: a building, not a city.
MAX_EXTENT_M = 2000.0
#: Map YAML and sidecar files (text): a hand-written file is a few kB.
MAX_YAML_BYTES = 1 << 20
#: Map images and text grids: a 4000 x 4000 PGM is 16 MB.
MAX_IMAGE_BYTES = 64 << 20


def check_geometry(
    where: str | Path, resolution: float, origin: tuple[float, float], shape: tuple[int, int]
) -> None:
    """Raise :class:`MapError` naming ``where`` unless resolution, origin and size are plausible."""
    if not (math.isfinite(resolution) and MIN_RESOLUTION_M <= resolution <= MAX_RESOLUTION_M):
        raise MapError(
            f"{where}: resolution {resolution} m per cell is outside {MIN_RESOLUTION_M} .. {MAX_RESOLUTION_M}"
        )
    if not all(math.isfinite(v) and abs(v) <= MAX_COORD_M for v in origin):
        raise MapError(f"{where}: origin {list(origin)} must be within ±{MAX_COORD_M:g} m")
    rows, cols = shape
    if rows * cols > MAX_CELLS:
        raise MapError(
            f"{where}: {cols} x {rows} cells is more than {MAX_CELLS} (a 400 x 400 m floor at 0.1 m)"
        )
    if max(rows, cols) * resolution > MAX_EXTENT_M:
        raise MapError(
            f"{where}: the map is {cols * resolution:g} x {rows * resolution:g} m, more than "
            f"{MAX_EXTENT_M:g} m across (wrong resolution?)"
        )


def _read_bounded(p: Path, limit: int) -> bytes:
    """The bytes of ``p``, refusing (MapError) a file larger than ``limit`` without reading it all."""
    try:
        with p.open("rb") as fh:
            data = fh.read(limit + 1)
    except OSError as e:
        raise MapError(f"{p}: cannot read: {e.strerror or e}") from e
    if len(data) > limit:
        raise MapError(f"{p}: larger than {limit} bytes; not a map file?")
    return data


def sidecar_path(map_path: Path) -> Path:
    """Where the sidecar of a map lives: ``lab.yaml`` → ``lab.nav.yaml``, ``room.txt`` → ``room.nav.yaml``."""
    return map_path.with_name(map_path.name.split(".")[0] + SIDECAR_SUFFIX)


def map_in_folder(folder: str | Path) -> Path | None:
    """The map file of a map folder (``maps/lab`` → ``maps/lab/lab.yaml``), or None.

    ``<folder name>.yaml`` first, then the one other map YAML (not the ``.nav.yaml`` sidecar),
    then ``layout.yaml`` (a layout is a map too).
    """
    d = Path(folder)
    if not d.is_dir():
        return None
    own = d / f"{d.name}.yaml"
    if own.is_file():
        return own
    ymls = [
        y for y in sorted(d.glob("*.yaml")) if y.name != "layout.yaml" and not y.name.endswith(SIDECAR_SUFFIX)
    ]
    if ymls:
        return ymls[0]
    layout = d / "layout.yaml"
    return layout if layout.is_file() else None


def bundled_maps_dir() -> Path | None:
    """The ``maps/`` folder shipped beside the source (``maps/lab``, ``maps/clinic``), or None."""
    for parent in Path(__file__).resolve().parents:
        d = parent / "maps"
        if d.is_dir() and any(map_in_folder(sub) for sub in d.iterdir()):
            return d
    return None


def bundled_map_names() -> list[str]:
    """Names of the bundled maps (``lab``, ``clinic``), sorted; empty when none ship here."""
    d = bundled_maps_dir()
    return [] if d is None else sorted(sub.name for sub in d.iterdir() if map_in_folder(sub))


def bundled_map(name: str = "lab") -> Path:
    """The map file of a bundled map (``maps/<name>/``). :raises MapError: naming the known ones."""
    d = bundled_maps_dir()
    found = map_in_folder(d / name) if d is not None and name and "/" not in name else None
    if found is None:
        known = ", ".join(bundled_map_names()) or "none here"
        raise MapError(f"no bundled map {name!r} (bundled: {known})")
    return found


def load_map(path: str | Path) -> NavMap:
    """Load a map: ROS YAML (+ PGM/PNG), a ``.txt`` grid, or a ``layout.yaml``; with its sidecar."""
    p = Path(path)
    if not p.is_file():
        raise MapError(f"{p}: map file not found")
    if p.suffix.lower() == ".txt":
        grid, resolution, origin = _load_text_grid(p)
    elif p.suffix.lower() in (".yaml", ".yml"):
        doc = _read_yaml(p)
        if "furniture" in doc or "size_m" in doc:
            from uwbnav.planning.layout import Layout

            return Layout.from_dict(doc, source=p).to_navmap(path=p)
        grid, resolution, origin = _load_ros(p, doc)
    else:
        raise MapError(f"{p}: unknown map type {p.suffix!r} (expected a ROS .yaml or a .txt grid)")
    nav = NavMap(grid, resolution, origin, path=p, name=p.name.split(".")[0])
    side = sidecar_path(p)
    if side.is_file():
        apply_sidecar(nav, _read_yaml(side), side)
    return nav


def _read_yaml(p: Path) -> dict[str, Any]:
    data = _read_bounded(p, MAX_YAML_BYTES)
    try:
        doc = yaml.safe_load(data.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise MapError(f"{p}: cannot read: {e}") from e
    except yaml.YAMLError as e:
        raise MapError(f"{p}: not valid YAML: {str(e).splitlines()[0]}") from e
    except RecursionError:
        raise MapError(f"{p}: not valid YAML: nested too deeply") from None
    if not isinstance(doc, dict):
        raise MapError(f"{p}: expected a mapping of keys at the top level")
    return doc


def _number(doc: dict[str, Any], key: str, where: str | Path, *, default: float | None = None) -> float:
    if key not in doc:
        if default is None:
            raise MapError(f"{where}: missing field {key!r}")
        return default
    v = doc[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise MapError(f"{where}: field {key!r} must be a finite number, got {v!r}")
    return float(v)


# -- ROS map_server ------------------------------------------------------------------------------


def _load_ros(p: Path, doc: dict[str, Any]) -> tuple[np.ndarray, float, tuple[float, float]]:
    image = doc.get("image")
    if not isinstance(image, str) or not image:
        raise MapError(f"{p}: missing field 'image' (the PGM/PNG file beside the YAML)")
    resolution = _number(doc, "resolution", p)
    if not MIN_RESOLUTION_M <= resolution <= MAX_RESOLUTION_M:
        raise MapError(
            f"{p}: field 'resolution' must be {MIN_RESOLUTION_M} .. {MAX_RESOLUTION_M} m per cell, got {resolution}"
        )
    origin = doc.get("origin")
    if (
        not isinstance(origin, list)
        or len(origin) not in (2, 3)
        or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in origin
        )
    ):
        raise MapError(f"{p}: field 'origin' must be [x, y, yaw] in metres/radians, got {origin!r}")
    if len(origin) == 3 and abs(origin[2]) > 1e-9:
        raise MapError(f"{p}: field 'origin' has yaw {origin[2]}; rotated maps are not supported, use 0")
    negate = doc.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise MapError(f"{p}: field 'negate' must be 0 or 1, got {negate!r}")
    occ = _number(doc, "occupied_thresh", p, default=0.65)
    free = _number(doc, "free_thresh", p, default=0.196)
    if not (0.0 <= free <= occ <= 1.0):
        raise MapError(f"{p}: need 0 <= free_thresh ({free}) <= occupied_thresh ({occ}) <= 1")
    mode = doc.get("mode", "trinary")
    if mode not in ("trinary", "scale", "raw"):
        raise MapError(f"{p}: field 'mode' must be trinary, scale or raw, got {mode!r}")
    img_path = (p.parent / image) if not Path(image).is_absolute() else Path(image)
    if not img_path.is_file():
        # a name with a line break or other control character is shown quoted: one line
        shown = str(img_path) if str(img_path).isprintable() else repr(str(img_path))
        raise MapError(f"{p}: field 'image': file {shown} not found")
    values, maxval = read_image(img_path)
    check_geometry(p, resolution, (float(origin[0]), float(origin[1])), values.shape[:2])
    if mode == "raw":
        # Raw mode stores occupancy 0..100 directly; anything else (255) is unknown.
        known = values <= 100
        occupied = values > occ * 100
        grid = occupied | ~known
    else:
        prob = values / maxval if negate else (maxval - values) / maxval
        occupied = prob > occ
        free_cells = prob < free
        # Unknown space is an obstacle for a blind walker: nobody has checked it is clear.
        grid = occupied | ~free_cells
    # Image row 0 is the top of the plan (largest y); grid row 0 is the bottom.
    return np.ascontiguousarray(grid[::-1]), resolution, (float(origin[0]), float(origin[1]))


def read_image(path: Path) -> tuple[np.ndarray, float]:
    """Grey values of a PGM (P2/P5, parsed here) or PNG (matplotlib) as ``(float array, maxval)``."""
    suffix = path.suffix.lower()
    if suffix == ".pgm":
        return _read_pgm(path)
    if suffix == ".png":
        import matplotlib.image as mpimg

        data = _read_bounded(path, MAX_IMAGE_BYTES)
        # Size from the IHDR chunk before decoding: a small PNG can inflate to gigabytes.
        if len(data) >= 24 and data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR":
            width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
            if width * height > MAX_CELLS:
                raise MapError(f"{path}: PNG is {width} x {height} pixels, more than {MAX_CELLS} cells")
        try:
            img = np.asarray(mpimg.imread(io.BytesIO(data), format="png"), dtype=np.float64)
        except Exception as e:  # Pillow raises its own classes (DecompressionBombError, ...)
            raise MapError(f"{path}: cannot read PNG: {e}") from e
        if img.ndim == 3:
            img = img[..., :3].mean(axis=2)
        if img.max(initial=0.0) > 1.0:  # integer PNGs come back unscaled
            img = img / 255.0
        return np.round(img * 255.0), 255.0
    raise MapError(f"{path}: unsupported image type {suffix!r} (expected .pgm or .png)")


_PGM_TOKEN = re.compile(rb"\s*(?:#[^\n]*\n\s*)*(\S+)")


def _read_pgm(path: Path) -> tuple[np.ndarray, float]:
    data = _read_bounded(path, MAX_IMAGE_BYTES)
    pos = 0
    tokens: list[bytes] = []
    for _ in range(4):
        m = _PGM_TOKEN.match(data, pos)
        if not m:
            raise MapError(f"{path}: truncated PGM header")
        tokens.append(m.group(1))
        pos = m.end()
    magic = tokens[0]
    if magic not in (b"P5", b"P2"):
        raise MapError(f"{path}: not a PGM image (magic {magic!r}, expected P5 or P2)")
    try:
        width, height, maxval = (int(t) for t in tokens[1:])
    except ValueError as e:
        raise MapError(f"{path}: bad PGM header (width, height, maxval): {e}") from e
    if width < 1 or height < 1 or not (1 <= maxval <= 65535):
        raise MapError(f"{path}: bad PGM size {width}x{height} or maxval {maxval}")
    if width * height > MAX_CELLS:
        raise MapError(f"{path}: PGM is {width} x {height} pixels, more than {MAX_CELLS} cells")
    if magic == b"P5":
        pos += 1  # exactly one whitespace byte separates the header from the raster
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
        need = width * height * dtype.itemsize
        raster = data[pos : pos + need]
        if len(raster) < need:
            raise MapError(
                f"{path}: PGM raster has {len(raster)} bytes, {need} expected for {width}x{height}"
            )
        values = np.frombuffer(raster, dtype=dtype).reshape(height, width)
    else:
        try:
            nums = [int(t) for t in re.sub(rb"#[^\n]*", b"", data[pos:]).split()]
        except ValueError as e:
            raise MapError(f"{path}: bad number in ASCII PGM raster: {e}") from e
        if len(nums) < width * height:
            raise MapError(f"{path}: ASCII PGM has {len(nums)} values, {width * height} expected")
        values = np.array(nums[: width * height]).reshape(height, width)
    return values.astype(np.float64), float(maxval)


def write_pgm(path: Path, blocked: np.ndarray) -> None:
    """Write obstacles (grid row 0 = bottom) as a binary PGM: 0 = occupied, 254 = free (ROS style)."""
    img = np.where(blocked[::-1], 0, 254).astype(np.uint8)
    h, w = img.shape
    path.write_bytes(b"P5\n# uwbnav map\n%d %d\n255\n" % (w, h) + img.tobytes())


def save_map(nav: NavMap, directory: str | Path, name: str) -> Path:
    """Write ``name.yaml`` + ``name.pgm`` + ``name.nav.yaml`` into ``directory``; returns the YAML path."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    write_pgm(d / f"{name}.pgm", nav.grid)
    meta = {
        "image": f"{name}.pgm",
        "resolution": nav.resolution_m,
        "origin": [nav.origin_xy[0], nav.origin_xy[1], 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        "mode": "trinary",
    }
    yaml_path = d / f"{name}.yaml"
    yaml_path.write_text(yaml.safe_dump(meta, sort_keys=False), encoding="utf-8")
    side: dict[str, Any] = {
        "destinations": [
            {"name": x.name, "x": round(x.x_m, 4), "y": round(x.y_m, 4), "spoken": dict(x.spoken)}
            for x in nav.destinations
        ],
        "anchors": [a.to_dict() for a in nav.anchors],
    }
    if nav.doorway_xy is not None:
        side["doorway"] = {"x": nav.doorway_xy[0], "y": nav.doorway_xy[1]}
    (d / f"{name}{SIDECAR_SUFFIX}").write_text(
        "# uwbnav map sidecar: destinations and anchors (see maps/README.md)\n"
        + yaml.safe_dump(side, sort_keys=False, allow_unicode=True),
        encoding="utf-8",
    )
    return yaml_path


# -- text grid -----------------------------------------------------------------------------------


def _load_text_grid(p: Path) -> tuple[np.ndarray, float, tuple[float, float]]:
    try:
        text = _read_bounded(p, MAX_IMAGE_BYTES).decode("utf-8")
    except UnicodeDecodeError as e:
        raise MapError(f"{p}: cannot read: {e}") from e
    resolution = 0.1
    origin = (0.0, 0.0)
    rows: list[list[bool]] = []
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.rstrip()
        if line.startswith(";"):
            key, _, value = line[1:].partition(":")
            key = key.strip()
            try:
                if key == "resolution":
                    resolution = float(value)
                elif key == "origin":
                    ox, oy = (float(v) for v in value.replace(",", " ").split())
                    origin = (ox, oy)
                else:
                    raise MapError(f"{p}:{lineno}: unknown header field {key!r} (resolution, origin)")
            except ValueError as e:
                if isinstance(e, MapError):
                    raise
                raise MapError(f"{p}:{lineno}: bad value for header field {key!r}: {value.strip()!r}") from e
            continue
        if not line:
            continue
        bad = next((i for i, ch in enumerate(line) if ch not in "#.?"), None)
        if bad is not None:
            raise MapError(
                f"{p}:{lineno}: column {bad + 1}: unexpected {line[bad]!r} "
                "(use '#' obstacle, '.' free, '?' unknown)"
            )
        if rows and len(line) != len(rows[0]):
            raise MapError(f"{p}:{lineno}: row has {len(line)} cells, the first row has {len(rows[0])}")
        if (len(rows) + 1) * len(line) > MAX_CELLS:
            raise MapError(f"{p}:{lineno}: the text grid has more than {MAX_CELLS} cells")
        rows.append([ch != "." for ch in line])
    if not rows:
        raise MapError(f"{p}: the text grid has no rows")
    if not (math.isfinite(resolution) and MIN_RESOLUTION_M <= resolution <= MAX_RESOLUTION_M):
        raise MapError(
            f"{p}: header field 'resolution' must be {MIN_RESOLUTION_M} .. {MAX_RESOLUTION_M} m per cell, "
            f"got {resolution}"
        )
    check_geometry(p, resolution, origin, (len(rows), len(rows[0])))
    # First text line is the top of the plan.
    return np.array(rows[::-1], dtype=bool), resolution, origin


# -- sidecar -------------------------------------------------------------------------------------


def apply_sidecar(nav: NavMap, doc: dict[str, Any], where: Path) -> None:
    """Fill ``nav.destinations``, ``nav.anchors`` and ``nav.doorway_xy`` from a sidecar mapping."""
    unknown = set(doc) - {"destinations", "anchors", "doorway"}
    if unknown:
        raise MapError(
            f"{where}: unknown field(s) {', '.join(sorted(unknown))} (destinations, anchors, doorway)"
        )
    nav.destinations = parse_destinations(doc.get("destinations", []), where, nav)
    nav.anchors = parse_anchors(doc.get("anchors", []), where)
    if doc.get("doorway") is not None:
        door = doc["doorway"]
        if not isinstance(door, dict):
            raise MapError(f"{where}: field 'doorway' must be a mapping with x and y")
        nav.doorway_xy = (_number(door, "x", where), _number(door, "y", where))


def parse_destinations(items: Any, where: Path, nav: NavMap | None = None) -> list[Destination]:
    """Validate ``[{name, x, y, spoken: {en, vi, ...}}, ...]``."""
    if not isinstance(items, list):
        raise MapError(f"{where}: field 'destinations' must be a list")
    out: list[Destination] = []
    seen: set[str] = set()
    for i, item in enumerate(items):
        at = f"destinations[{i}]"
        if not isinstance(item, dict):
            raise MapError(f"{where}: {at} must be a mapping with name, x, y, spoken")
        name = item.get("name")
        if not isinstance(name, str) or not name.strip():
            raise MapError(f"{where}: {at}.name must be a non-empty string, got {name!r}")
        if name.lower() in seen:
            raise MapError(f"{where}: {at}.name {name!r} is used twice")
        seen.add(name.lower())
        x = _number(item, "x", f"{where}: {at}")
        y = _number(item, "y", f"{where}: {at}")
        spoken = item.get("spoken", {"en": name})
        if not isinstance(spoken, dict) or not all(
            isinstance(k, str) and isinstance(v, str) and v.strip() for k, v in spoken.items()
        ):
            raise MapError(f"{where}: {at}.spoken must map language codes to non-empty names, got {spoken!r}")
        if nav is not None and not nav.in_bounds(nav.world_to_cell(x, y)):
            raise MapError(f"{where}: {at} ({name!r}) at ({x}, {y}) lies outside the map")
        out.append(Destination(name.strip(), x, y, dict(spoken)))
    return out


def parse_anchors(items: Any, where: Path) -> list[Anchor]:
    """The anchors of a sidecar or layout (:func:`uwbnav.anchors.parse_anchors`), errors as MapError."""
    try:
        return _parse_anchors(items, where)
    except AnchorError as e:
        raise MapError(str(e)) from e
