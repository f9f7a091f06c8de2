"""The daemon: the clock-free :class:`~uwbnav.daemon.navigator.Navigator` core and the asyncio
process around it (config, sources, recorder, watchdog, map watching)."""
