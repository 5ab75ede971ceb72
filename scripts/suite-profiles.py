#!/usr/bin/env python3
# Generates the suite's chamber profiles (kept in profiles/data; tests check them against the
# ISA and the sine they stand for).
import math
import os, sys
out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "profiles", "data") + "/"
def seg(kind, name, dur, t=None, p=None, band=None):
    s = f'\n[[segment]]\ntype = "{kind}"\nname = "{name}"\n'
    if t is not None: s += f'temperature_c = {t}\n'
    if p is not None: s += f'pressure_kpa = {p}\n'
    s += f'duration_s = {dur}\n'
    if band is not None: s += f'band_c = {band}\n'
    return s
r0 = 6356766.0
def isa(z):
    h = r0 * z / (r0 + z)
    if h <= 11000:
        T = 288.15 - 0.0065 * h
        p = 101325.0 * (T / 288.15) ** (9.80665 / (287.05287 * 0.0065))
    else:
        T = 216.65
        p = 22632.06 * math.exp(-9.80665 * (h - 11000) / (287.05287 * 216.65))
    return T - 273.15, p / 1000.0
txt = '''# A radiosonde-like ascent (issue #14's scenario suite): 5 m/s from the ground to 12 km through
# the ISA (ISO 2533), one ramp per 500 m, limited to what the chamber can do (-40 °C, 20 kPa),
# then a hold at the top. The targets are the ISA's at each 500 m, rounded to 0.01 (a test checks
# them against profiles/isa.h).
format = "tvac-profile/1"

[profile]
name = "Radiosonde"
description = "5 m/s ascent to 12 km through the ISA, chamber-limited"
start_temperature_c = 15.0
start_pressure_kpa = 101.33

[chamber]
min_temperature_c = -40.0
min_pressure_kpa = 20.0
'''
txt += seg('soak', 'ground', 300)
for k in range(1, 25):
    z = 500.0 * k
    T, p = isa(z)
    T = max(T, -40.0); p = max(p, 20.0)
    txt += seg('ramp', f'ascent to {z/1000:g} km', 100, round(T, 2), round(p, 2))
txt += seg('soak', 'top', 300)
open(out + 'radiosonde.toml', 'w').write(txt)

txt = '''# Sinusoidal air (issue #14's scenario suite): three periods of -10 ± 10 °C with a 10 min period
# at a constant 50 kPa, after a 5 min soak; the sine as 15 s ramps between its values (a test checks
# them against the sine).
format = "tvac-profile/1"

[profile]
name = "Sinusoid"
description = "air -10 ± 10 °C, 600 s period, at 50 kPa"
start_temperature_c = -10.0
start_pressure_kpa = 50.0

[chamber]
min_temperature_c = -40.0
min_pressure_kpa = 20.0
'''
txt += seg('soak', 'soak', 300)
for k in range(1, 121):
    t = 15.0 * k
    txt += seg('ramp', f'sine {k}', 15, round(-10.0 + 10.0 * math.sin(2 * math.pi * t / 600.0), 3))
txt += seg('soak', 'hold', 300)
open(out + 'sinusoid.toml', 'w').write(txt)

txt = '''# A +20 K air step at 50 kPa after a long soak (issue #14's scenario suite): the response time of
# an estimate (t63, t90) and its noise at constant air. The step is as fast as the chamber goes
# (20 s at 60 °C/min).
format = "tvac-profile/1"

[profile]
name = "Step"
description = "-20 °C soak at 50 kPa, then a +20 K step"
start_temperature_c = -20.0
start_pressure_kpa = 50.0

[chamber]
min_temperature_c = -40.0
min_pressure_kpa = 20.0
'''
txt += seg('soak', 'soak', 1800)
txt += seg('ramp', 'step', 20, 0.0)
txt += seg('soak', 'hold', 1200)
open(out + 'step.toml', 'w').write(txt)

txt = '''# A pressure-only cycle at constant air (issue #14's scenario suite): 100 -> 20 -> 100 kPa at
# -20 °C. The air does not move; an estimate that moves follows its own pressure law.
format = "tvac-profile/1"

[profile]
name = "Pressure cycle"
description = "100 -> 20 -> 100 kPa at a constant -20 °C"
start_temperature_c = -20.0
start_pressure_kpa = 100.0

[chamber]
min_temperature_c = -40.0
min_pressure_kpa = 20.0
'''
txt += seg('soak', 'ground', 600)
txt += seg('ramp', 'pump down', 60, None, 20.0)
txt += seg('soak', 'low', 600)
txt += seg('ramp', 'vent', 60, None, 100.0)
txt += seg('soak', 'vented', 600)
open(out + 'pressure-cycle.toml', 'w').write(txt)
