"""A number from a CSV cell or a JSON value of regbench's outputs, for the scripts (/usr/bin/python3).

The outputs write NaN as an empty cell, "nan" or JSON null, and ±infinity as "inf" / "-inf" (JSON has
neither); `number` reads all of them back, and anything that is not a number as NaN.
"""
import math


def number(v):
    if v is None or v == "":
        return math.nan
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan
