"""Hardware drivers and their fakes: async sources of records, and the speech/tone sinks.

Hardware libraries (pyserial, smbus2, spidev, gpiozero pins, pyttsx3) are imported only inside
the modules that drive them, so the package imports on any PC.
"""
