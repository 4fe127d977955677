#!/usr/bin/python3
"""Writes the seed corpus of fuzz_mission (tests/fuzz/corpus/mission/).

Each seed is an input of fuzz_mission.cpp laid out as FuzzedDataProvider reads it: integers
from the end of the input (the first one read is the last byte; an integer of a range wider than
a byte takes its bytes most significant first), data from the front. The seeds are the shipped
scenarios' missions cut into parts and delivered (in order, reversed with repeats and strays,
two uploads interleaved) and the refusals of test_app_mission on the waypoint route (a corner
sharper than 170 deg, a speed just above the box, a NaN waypoint, a bad CRC), plus one raw image
for the image mode. The corpus also keeps the inputs of past findings as they were found (not
written here): depth-knots-at-one-depth-1e-300-apart.

Usage: tests/fuzz/mission_seeds.py [OUT_DIR]
"""
import os
import struct
import sys

# Sizes of fuzz_mission.cpp and firmware/mission (default host build).
MAX_WAYPOINTS, MAX_KNOTS, MAX_CHANGES, MAX_FLEET = 10, 8, 2, 16
MAX_BYTES = 55 + MAX_WAYPOINTS * 16 + MAX_KNOTS * 16 + MAX_CHANGES * (16 + MAX_FLEET * 40) + 2
MAX_PARTS = (MAX_BYTES + 43) // 44
IMAGE_CAP = MAX_PARTS * 44 + 64
CONFIGS = 12  # 3 scenarios x 4 vehicles
LAWNMOWER, DIAMOND = 0, 1  # scenario indices of fuzz_mission.cpp
IMAGE_SIZE = {LAWNMOWER: 201, DIAMOND: 361}  # 8 waypoints 1 knot; 5 waypoints 3 knots 1 change


class Seed:
    def __init__(self):
        self.front = bytearray()
        self.tail = bytearray()  # in reading order

    def range(self, lo, hi, v):
        assert lo <= v <= hi
        span, x, n = hi - lo, v - lo, 0
        while n < 8 and (span >> (8 * n)) > 0:
            n += 1
        self.tail += x.to_bytes(n, "big") if n else b""
        return self

    def u8(self, v):
        return self.range(0, 255, v)

    def u16(self, v):
        return self.range(0, 65535, v)

    def flag(self, b):
        return self.u8(1 if b else 0)

    def data(self, b):
        self.front += b
        return self

    def bytes(self):
        return bytes(self.front) + bytes(reversed(self.tail))


def crc16(b):  # CRC-16/CCITT-FALSE
    crc = 0xFFFF
    for byte in b:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


def lawnmower_image():
    """The mission of lawnmower4.toml as encode_mission writes it."""
    wp = [(0, 0), (90, 0), (90, 40), (0, 40), (0, 80), (90, 80), (90, 120), (0, 120)]
    b = struct.pack("<BHQBBBB", 1, 1, 0, 4, len(wp), 1, 0)
    b += struct.pack("<5d", 15.0, 6.0, 1.2, 1.2, 0.0)
    for x, y in wp:
        b += struct.pack("<2d", x, y)
    b += struct.pack("<2d", 0.0, -8.0)
    return b + crc16(b).to_bytes(2, "big")


def upload_header(s, config, sources):
    s.u8(1).range(0, CONFIGS - 1, config).range(1, 3, sources)


def scenario_source(s, scenario, mutations=(), post=None):
    """A source from a scenario's mission; mutations: (field, edge value) writers, one per
    mutate() call."""
    s.u8(1 + 4 * scenario)
    s.range(0, 4, len(mutations))
    for which, value in mutations:
        which(s)
        value(s)
    s.range(0, IMAGE_SIZE[scenario] - 1, post[0] if post else 0)  # the byte a damage is at
    s.range(0, 5, post[1] if post else 0)
    if post and post[1] == 1:
        s.range(0, 7, post[2])
    s.flag(False)  # the upload id is the image's


def field(w, d, c, which):
    return lambda s: s.range(0, MAX_WAYPOINTS - 1, w).range(0, MAX_KNOTS - 1, d).range(
        0, MAX_CHANGES - 1, c).range(0, 18, which)


def edge_case(k, flag=None):
    def f(s):
        s.range(0, 15, k)
        if flag is not None:
            s.flag(flag)
    return f


def whole(s, source, parts, to_all=True, order=None, extras=None):
    """op 4/5 on `source`: a permutation (the swap indices of the Fisher-Yates loop) giving
    `order`, then one extra byte per part (1: repeat, 2: a stray copy)."""
    s.u8((source << 3) | (4 if to_all else 5))
    perm = list(range(parts))
    want = order or list(range(parts))
    for k in range(parts - 1, 0, -1):  # choose j so that position k ends up holding want[k]
        j = perm.index(want[k])
        s.range(0, k, j)
        perm[k], perm[j] = perm[j], perm[k]
    assert perm == want
    for k in range(parts):
        s.u8(extras[k] if extras else 0)


def step(s, kind=0):
    s.u8(6).range(0, 3, kind)


def part(s, source, parts, k, target=2):
    s.u8(source << 3).range(0, parts - 1, k).u8(target)


def seeds():
    lawn_parts, diamond_parts = [(IMAGE_SIZE[k] + 43) // 44 for k in (LAWNMOWER, DIAMOND)]
    out = {}

    s = Seed()
    upload_header(s, 1, 1)
    scenario_source(s, LAWNMOWER)
    whole(s, 0, lawn_parts)
    step(s)
    out["lawnmower_in_order"] = s

    s = Seed()
    upload_header(s, 5, 1)
    scenario_source(s, DIAMOND)
    whole(s, 0, diamond_parts, to_all=False, order=list(reversed(range(diamond_parts))),
          extras=[0, 0, 1, 0, 2, 0, 0, 1, 0])
    step(s, 1)
    out["diamond_reversed_repeats_strays"] = s

    s = Seed()
    upload_header(s, 2, 2)
    scenario_source(s, LAWNMOWER)
    scenario_source(s, DIAMOND)
    part(s, 0, lawn_parts, 0)
    part(s, 1, diamond_parts, 3)  # another upload begins: the first is incomplete
    whole(s, 0, lawn_parts)
    step(s)
    whole(s, 1, diamond_parts)
    step(s, 1)
    out["two_uploads_interleaved"] = s

    # Refusals (the waypoint route, vehicle 2 of its scenario).
    refusals = {
        # waypoint 2 at (0, 1e-300): the corner at waypoint 1 turns by 180 deg
        "refuse_sharp_corner": [(field(2, 0, 0, 12), edge_case(0)),
                                (field(2, 0, 0, 13), edge_case(11, True))],
        # cruise speed the next double above 0.8 x 2 m/s
        "refuse_speed_above_box": [(field(0, 0, 0, 9), edge_case(7))],
        "refuse_nan_waypoint": [(field(1, 0, 0, 13), edge_case(9))],
    }
    for name, muts in refusals.items():
        s = Seed()
        upload_header(s, 5, 1)
        scenario_source(s, DIAMOND, muts)
        whole(s, 0, diamond_parts)
        step(s)
        out[name] = s
    s = Seed()
    upload_header(s, 5, 1)
    scenario_source(s, DIAMOND, post=(40, 1, 4))  # one bit of the route flipped
    whole(s, 0, diamond_parts)
    out["refuse_bad_crc"] = s

    s = Seed()
    s.u8(0).range(0, CONFIGS - 1, 0).flag(False).data(lawnmower_image())
    out["image_lawnmower"] = s
    return out


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    dest = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "corpus", "mission")
    os.makedirs(dest, exist_ok=True)
    for name, s in seeds().items():
        with open(os.path.join(dest, name), "wb") as f:
            f.write(s.bytes())


if __name__ == "__main__":
    main()
