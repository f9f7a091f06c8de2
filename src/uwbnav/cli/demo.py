"""``uwbnav demo``: one simulated trip in the bundled room, the real daemon code, every instruction printed.

Each line is what the simulated user heard: the simulated time, where they really stood, and the
words. ``--speak`` also voices the instructions through the speech sink (espeak-ng + aplay) when
a TTS engine works on this machine; the trip is simulated first (faster than real time) and then
spoken in order.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from uwbnav.cli.maps import MAP_HELP

#: A trip that shows the whole protocol: a turn on the spot ended by the chime, the walk off, a
#: corner taken walking, the arrival. Not every seed arrives (docs/simulation.md has the rates).
DEMO_SEED = 5


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the sub-command."""
    p = sub.add_parser(
        "demo",
        description="Walk a simulated person through maps/lab with the real positioning, planning "
        "and guidance code on simulated UWB, IMU and buttons.",
    )
    p.add_argument("--seed", type=int, default=DEMO_SEED, help=f"which trip (default {DEMO_SEED})")
    p.add_argument("--map", default="lab", metavar="MAP", help=f"{MAP_HELP} (default lab)")
    p.add_argument("--speak", action="store_true", help="also say the instructions aloud (espeak-ng + aplay)")
    p.add_argument("--plot", metavar="PNG", help="also draw the trip to this PNG")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Simulate the trip and print it; exit 1 if the trip failed."""
    from uwbnav.cli import checks
    from uwbnav.cli.maps import resolve_map
    from uwbnav.sim.trial import TrialSpec, run_trial

    checks.seed("--seed", args.seed)
    if args.plot:
        checks.output_dir("--plot", Path(args.plot).parent)  # plot_trial creates missing folders
        if Path(args.plot).is_dir():
            checks.output_file("--plot", args.plot)
    map_path = str(resolve_map(args.map))
    result = run_trial(TrialSpec(args.seed, map_path))
    print(
        f"Simulated trip in {map_path} (seed {args.seed}): from ({result.start_xy[0]:.2f}, "
        f"{result.start_xy[1]:.2f}) to {result.destination} ({result.goal_xy[0]:.2f}, {result.goal_xy[1]:.2f})"
    )
    for line in route_lines(result):
        print(f"  {line}")
    for s in result.says:
        print(f"  {s.t:6.1f} s  ({s.true_xy[0]:.2f}, {s.true_xy[1]:.2f})  {_shown(s.text, s.tone)}")
    print(
        f"{result.outcome}: walked {result.walked_m:.1f} m in {result.time_s:.1f} s "
        f"(path ratio {result.path_ratio:.2f}); {'no collision' if not result.collision else 'COLLISION'}"
    )
    if args.plot:
        from uwbnav.sim.plot import plot_trial

        print(f"plot: {plot_trial(result, args.plot)}")
    if args.speak:
        from uwbnav.guidance.voice import ARRIVAL_TONE
        from uwbnav.records import Say

        _speak([Say(s.t, s.command, s.text) for s in result.says if s.tone != ARRIVAL_TONE])
    return 0 if result.success else 1


def _shown(text: str, tone: str | None) -> str:
    """The printed line for a phrase: an earcon is marked as one, so it does not read as words twice.

    The arrival earcon is followed by the words it stands for; the alert is the "Stop." itself.
    """
    from uwbnav.guidance.voice import ARRIVAL_TONE, STOP_TONE

    shown = {ARRIVAL_TONE: "(arrival tone)", STOP_TONE: "{text} (alert: three beeps)"}
    return shown.get(tone or "", "{text}").format(text=text)


def route_lines(result) -> list[str]:
    """The trip's distances, shown as the voice says them.

    The voice says the length of the daemon's first route (planned from its first fix, around
    the inflated furniture) rounded the way :func:`uwbnav.guidance.spoken_distance_m` rounds it;
    the shortest walk into the arrival circle from the true start (what the path ratio divides
    by) is another, shorter figure, so it is named as such.
    """
    from uwbnav.guidance import spoken_distance_m
    from uwbnav.guidance.catalog import format_number

    shortest = f"shortest walk from the true start into the arrival circle: {result.optimal_m:.1f} m"
    if not result.routes:
        return ["route: none planned", shortest]
    planned = result.routes[0].length_m
    said = format_number(spoken_distance_m(planned))
    return [
        f'route: "{said} metres" as spoken ({planned:.2f} m planned from the first fix; speech says '
        "half metres below 3 m, whole metres above)",
        shortest,
    ]


def _speak(says: list) -> None:
    """Voice the instructions one after another through the aplay speech sink, if it works here."""
    import asyncio
    import tempfile

    async def go() -> None:
        from uwbnav.drivers.speech import make_speaker

        with tempfile.TemporaryDirectory(prefix="uwbnav-demo-") as cache:
            speaker = make_speaker("aplay", cache_dir=Path(cache))
            await speaker.start()
            try:
                for s in says:
                    speaker.say(s, "en")
                    await speaker.wait_idle()  # one at a time: nothing pre-empts the next line
            finally:
                await speaker.close()

    try:
        asyncio.run(go())
    except (ImportError, OSError, RuntimeError, ValueError) as e:
        print(f"--speak: speech unavailable ({e}); the instructions are printed above", file=sys.stderr)
