"""Loads a campaign's traffic.csv into the `traffic` library and checks it against the
campaign's own outputs (its trajectory files) and the procedure's fixes.

Usage: traffic_check.py OUT CAMPAIGN_TOML (the campaign file names its procedure)

Checked:
- `pandas.read_csv(..., parse_dates=["timestamp"])` gives timezone-aware UTC datetimes, and
  `traffic.core.Traffic(df)` holds one Flight per flight_id: the reference and every flight;
- each Flight starts at the campaign's start_time plus its gate time, and its duration and
  maximum altitude are those of its trajectory file;
- every position lies on the route: on the WGS84 geodesic of its leg (pyproj's geodesics,
  not ilc's), at the along-track distance of its trajectory file;
- the Flight's own distance flown (traffic's `cumulative_distance`, the sum of the WGS84
  chords between its samples) is the trajectory file's along-track distance with the corners
  of the route's turns cut: a pair of samples on one leg counts its along-track change, a
  pair on both sides of a fix the third side of the triangle its two along-track parts make
  with the turn there (the law of cosines, computed here from the trajectory file and the
  legs' azimuths).
"""

import csv
import datetime
import math
import sys
import tomllib
from pathlib import Path

import pandas as pd
import pyproj
from traffic.core import Traffic

FT_M = 0.3048
NM_M = 1852.0
# Positions are printed with all their digits: a point on its leg's geodesic is off it by
# rounding alone, and at its along-track distance to the geodesics' precision.
CROSS_TRACK_TOLERANCE_M = 0.01
ALONG_TRACK_TOLERANCE_M = 0.01
# The corners' chords are planar: over a chord of at most a kilometre the Earth's curvature
# changes it by parts in 1e9 and the ellipsoid's azimuths by less; 1e-6 of a 100-NM flight is
# 0.2 m.
CHORD_TOLERANCE = 1e-6
GEOD = pyproj.Geod(ellps="WGS84")


def fail(message):
    print(f"traffic-check: FAILED: {message}", file=sys.stderr)
    sys.exit(1)


def read_trajectory(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        fail(f"{path}: no samples")
    return rows


def degrees(value):
    """A procedure file's latitude or longitude: decimal degrees, or degrees, minutes,
    seconds and hemisphere ("40 25 54.0220 N")."""
    if isinstance(value, (int, float)):
        return float(value)
    d, m, s, hemisphere = value.split()
    sign = -1.0 if hemisphere in ("S", "W") else 1.0
    return sign * (float(d) + float(m) / 60.0 + float(s) / 3600.0)


def route_legs(procedure):
    """The legs (start, end) as (lat, lon) pairs, from the departure end through the fixes."""
    places = [procedure["departure_end"]] + procedure["fixes"]
    points = [(degrees(p["lat"]), degrees(p["lon"])) for p in places]
    return list(zip(points, points[1:]))


def corners(legs):
    """The route's fixes between legs as (along-track distance m, turn angle rad): where
    each leg ends, and how far the next leg's course turns from the one it arrives on."""
    out, start_m = [], 0.0
    for (a, b), (_, c) in zip(legs, legs[1:]):
        _, arrive_back, leg_m = GEOD.inv(a[1], a[0], b[1], b[0])
        depart, _, _ = GEOD.inv(b[1], b[0], c[1], c[0])
        start_m += leg_m
        turn = math.radians((depart - (arrive_back + 180.0) + 180.0) % 360.0 - 180.0)
        out.append((start_m, turn))
    return out


def chord_distance_m(turns, along):
    """The sum of the chords between consecutive along-track distances `along` on a route
    whose fixes are `turns` (along-track m, turn rad): a pair on one leg its change, a pair on
    both sides of a fix the chord of the corner (planar, exact to the Earth's curvature over
    a sample's few hundred metres)."""
    total = 0.0
    for x0, x1 in zip(along, along[1:]):
        inside = [(x, t) for x, t in turns if x0 < x < x1]
        if not inside:
            total += x1 - x0
            continue
        # Samples 2 s apart straddle at most one fix.
        (x_fix, turn), = inside
        a, b = x_fix - x0, x1 - x_fix
        total += math.sqrt(a * a + b * b + 2.0 * a * b * math.cos(turn))
    return total


def on_route(legs, lat, lon, along_m):
    """The cross-track distance of (lat, lon) from its leg's geodesic and the difference of
    its along-track distance on the route from `along_m`, m (the last leg goes on beyond its
    fix)."""
    start_m = 0.0
    for i, ((lat_a, lon_a), (lat_b, lon_b)) in enumerate(legs):
        az_ab, _, leg_m = GEOD.inv(lon_a, lat_a, lon_b, lat_b)
        az_ap, _, dist_ap = GEOD.inv(lon_a, lat_a, lon, lat)
        angle = math.radians(az_ap - az_ab)
        along, cross = dist_ap * math.cos(angle), dist_ap * math.sin(angle)
        last = i == len(legs) - 1
        if along_m <= start_m + leg_m or last:
            return abs(cross), start_m + along - along_m
        start_m += leg_m
    fail("no legs")


def main(out, campaign_path):
    out, campaign_path = Path(out), Path(campaign_path)
    campaign = tomllib.loads(campaign_path.read_text())
    procedure = tomllib.loads((campaign_path.parent / campaign["procedure"]).read_text())
    name = campaign["name"]
    start = campaign.get("start_time", datetime.datetime(2000, 1, 1, tzinfo=datetime.UTC))
    interval_s = campaign.get("departure_interval_s", 120.0)
    flights = campaign["flights"]

    df = pd.read_csv(out / "traffic.csv", parse_dates=["timestamp"])
    if str(df["timestamp"].dt.tz) != "UTC":
        fail(f"timestamps are not UTC datetimes: {df['timestamp'].dtype}")
    traffic = Traffic(df)
    expected_ids = {f"{name}-reference"} | {f"{name}-{j}" for j in range(1, flights + 1)}
    if set(traffic.flight_ids) != expected_ids or len(traffic) != len(expected_ids):
        fail(f"flight ids {sorted(traffic.flight_ids)}, expected {sorted(expected_ids)}")

    legs = route_legs(procedure)
    turns = corners(legs)
    worst_cross = worst_along = worst_chord = 0.0
    first = read_trajectory(out / "trajectories" / "flight_1.csv")
    cases = [(f"{name}-reference", 1, first, "reference")]
    for j in range(1, flights + 1):
        rows = first if j == 1 else read_trajectory(out / "trajectories" / f"flight_{j}.csv")
        cases.append((f"{name}-{j}", j, rows, "true"))
    for flight_id, j, rows, prefix in cases:
        flight = traffic[flight_id]
        if flight is None:
            fail(f"{flight_id}: not a Flight of the Traffic")
        if flight.flight_id != flight_id or not isinstance(flight.icao24, str):
            fail(f"{flight_id}: flight_id {flight.flight_id!r}, icao24 {flight.icao24!r}")
        samples = len(flight.data)
        if samples != len(rows):
            fail(f"{flight_id}: {samples} samples, its trajectory file has {len(rows)}")
        gate = pd.Timestamp(start) + pd.Timedelta(seconds=(j - 1) * interval_s)
        if flight.start != gate:
            fail(f"{flight_id}: starts at {flight.start}, expected {gate}")
        duration = pd.Timedelta(seconds=float(rows[-1]["t_s"]))
        if flight.duration != duration:
            fail(f"{flight_id}: lasts {flight.duration}, its trajectory file {duration}")
        max_ft = max(float(r[f"{prefix}_h_m"]) for r in rows) / FT_M
        if not math.isclose(flight.max("altitude"), max_ft, rel_tol=1e-12):
            fail(f"{flight_id}: maximum altitude {flight.max('altitude')} ft, ours {max_ft} ft")
        data = flight.data.sort_values("timestamp")
        for (lat, lon), row in zip(zip(data["latitude"], data["longitude"]), rows):
            cross, along = on_route(legs, lat, lon, float(row[f"{prefix}_x_m"]))
            worst_cross, worst_along = max(worst_cross, cross), max(worst_along, abs(along))
        along = [float(r[f"{prefix}_x_m"]) for r in rows]
        chords_nm = chord_distance_m(turns, along) / NM_M
        cumulative = flight.cumulative_distance(compute_gs=False).data["cumdist"].iloc[-1]
        # traffic's distance is the sum of the chords between samples, which cut the
        # corners of the route's turns.
        if not math.isclose(cumulative, chords_nm, rel_tol=CHORD_TOLERANCE):
            fail(
                f"{flight_id}: traffic's distance flown {cumulative} NM, the chords of ours "
                f"{chords_nm} NM (along track {(along[-1] - along[0]) / NM_M} NM)"
            )
        worst_chord = max(worst_chord, abs(cumulative / chords_nm - 1.0))
    if worst_cross > CROSS_TRACK_TOLERANCE_M:
        fail(f"a position lies {worst_cross} m off its leg's geodesic")
    if worst_along > ALONG_TRACK_TOLERANCE_M:
        fail(f"a position lies {worst_along} m from its along-track distance on the route")
    print(
        f"traffic-check: {len(traffic)} flights load into traffic; start times, durations and "
        f"maximum altitudes agree; positions at most {worst_cross:.2e} m off the route's "
        f"geodesics and {worst_along:.2e} m from their along-track distances; distances flown "
        f"{worst_chord:.1e} from the chords of ours"
    )


if __name__ == "__main__":
    if len(sys.argv) != 3:
        fail(__doc__)
    main(*sys.argv[1:])
