"""Every number of the CiberRato specification, in one place, named as the spec names it.

Sections refer to ``docs/spec.md``. Lengths are in robot diameters (units),
angles in radians unless the name says ``_DEG``, time in cycles unless it says ``_MS``.
"""

from __future__ import annotations

import math

# --- §1 geometry -------------------------------------------------------------------------
ROBOT_RADIUS = 0.5
WHEEL_BASE = 2 * ROBOT_RADIUS  # D in the pose update (§3.3)
CELL_SIZE = 2.0  # PATHCUBESIZE
WALL_HALF_WIDTH = 0.1  # walls are 0.2 thick, centred on cell borders (§7.2)
WALL_DEFAULT_HEIGHT = 4.0  # cbwall default; also the outer border's height
BORDER_HEIGHT = WALL_DEFAULT_HEIGHT
DEFAULT_LAB_NAME = "NO NAMED LAB"
DEFAULT_LAB_WIDTH = 16.0
DEFAULT_LAB_HEIGHT = 16.0
ROW_LAST_COLUMN = 39  # the hard-coded end of a horizontal run (§7.2; assumes 14 columns)
TARGET_DEFAULT_RADIUS = 2.0
BEACON_DEFAULT_HEIGHT = 0.0

# --- §3 motors and pose ------------------------------------------------------------------
MAX_POWER = 0.15  # motor inputs are clipped to ±MAX_POWER
NUM_IR_SENSORS = 4
IR_DEFAULT_ANGLES_DEG = (0.0, 60.0, -60.0, 180.0)  # centre, left, right, back

# --- §5 sensors ----------------------------------------------------------------------------
IR_APERTURE = math.pi / 6  # cone half-angle, 30°
IR_SATURATION_DISTANCE = 0.01  # d <= this reads IR_SATURATION_VALUE
IR_SATURATION_VALUE = 100.0
IR_QUANTUM = 0.1
GPS_QUANTUM = 0.1
GPS_OFFSET_RANGE = 1000.0  # offsets ~ U[0, GPS_OFFSET_RANGE) per simulator run
# What a fresh glibc process draws for the offsets (rand() with the default seed): the value
# the real simulator reports in practice. Used only when a caller asks for it explicitly.
GLIBC_DEFAULT_GPS_OFFSET = (1000.0 * 1804289383 / 2147483647, 1000.0 * 846930886 / 2147483647)
LINE_SENSOR_ELEMENTS = 7
LINE_SENSOR_AHEAD = 0.438
LINE_SENSOR_SPACING = 0.08
LINE_SENSOR_HALF_SPAN = 0.24  # element i sits at (AHEAD, HALF_SPAN - SPACING * i)
MESSAGE_RANGE = 8.0  # Say messages reach robots within this distance
MESSAGE_MAX_LENGTH = 100

# --- §6 built-in parameter defaults (SIMPARAM) ---------------------------------------------
DEFAULT_SIM_TIME = 1800
DEFAULT_CYCLE_TIME_MS = 50
DEFAULT_KEY_TIME = 1350
DEFAULT_COMPASS_NOISE = 2.0
DEFAULT_BEACON_NOISE = 2.0
DEFAULT_OBSTACLE_NOISE = 0.1
DEFAULT_MOTORS_NOISE = 1.5
DEFAULT_GPS_LIN_NOISE = 0.5
DEFAULT_GPS_DIR_NOISE = 5.0
DEFAULT_LINE_SENSOR_TRUE_PROB = 0.98
DEFAULT_BEACON_APERTURE = math.pi
DEFAULT_RETURN_TIME_PENALTY = 25.0
DEFAULT_ARRIVAL_TIME_PENALTY = 100.0
DEFAULT_COLLISION_WALL_PENALTY = 2.0
DEFAULT_COLLISION_ROBOT_PENALTY = 2.0
DEFAULT_TARGET_REWARD = 100.0
DEFAULT_HOME_REWARD = 100.0

# --- §8 live scores ------------------------------------------------------------------------
SCORE_BITS = 32  # the live score is an unsigned 32-bit integer (§8.1, §8.5.2)
# The widest whole number the files carry: a C int in the parameters, the unsigned live score in logs.
MAX_WHOLE_NUMBER = 2**SCORE_BITS - 1
COMPETITIVE_BASE_PENALTY = 100  # §8.6: the penalty starts at 100 + 100·nTargets in mode 0
COMPETITIVE_TARGET_PENALTY = 100  # per target, and for starting the return (§8.6)
COMPETITIVE_VISIT_SCORE = 100  # BASESCORE: added while VisitingLed is on in Running (§8.6)
COMPETITIVE_VISITING_OUTSIDE = 5  # per cycle VisitingLed is on outside every target (§8.6)
COMPETITIVE_RETURN_SCALE = 100  # 100 · distance to the start / distance at arrival (§8.6)
NOT_FINISHED_PENALTY = 15  # still Returning at SimTime (§8.6)
CONTROL_CELL_REWARD = 10  # per next loop cell or point entered (§8.1, §8.5.3, §8.5.4)
LINE_OFF_PENALTY = 10  # per Running cycle off the loop (modes 4 and 7, §8.5.3–8.5.4)
LINE_2022_PROBE = 0.5  # mode 4 loop walk: probe distance from a 1×1 cell centre (§8.5.3)
LINE_2023_PROBE = 0.2  # mode 7 loop walk: probe distance from a loop point (§8.5.4)
LINE_2023_MAX_POINTS = 500  # mode 7: the simulator exits when the loop grows past this (§8.5.4)
LINE_2023_CORNER = 1.1  # mode 7: |P[k+1] − P[k−1]|₁ below this is an acute corner (§8.5.4)
LINE_AWAY_DISTANCE = 0.5  # modes 5/6: +10 per cycle farther than this from every wall (§8.5.7)
LINE_AWAY_REWARD = 10
LINE_AWAY_MIN_HEIGHT = -1.0  # modes 5/6 consider walls of height > this (§8.5.7)

# --- §9 protocol -----------------------------------------------------------------------------
DEFAULT_PORT = 6000
MAX_REGISTRATION_BYTES = 1023
MAX_ACTION_BYTES = 1023
MAX_VIEWER_COMMAND_BYTES = 63
MAX_UDP_PAYLOAD = 65_507  # the most one IPv4 UDP datagram carries: the expanded <Lab> a viewer gets (§9.5)

# --- limits of this implementation (the original accepts anything and then hangs or crashes) ---
# A lab side longer than this is refused when the file is read: the official labs are 28×14, and
# a 1e9-unit lab would make the cell grid the scorers search (and the renderer) unbounded.
MAX_LAB_SIZE = 200.0  # units per side (100 cells); also what the GPS observation's bounds cover
MAX_SENSOR_LATENCY = 1000  # cycles; every sensor keeps a FIFO of this length (§5.1)
# The limits below bound the work a file can cause before anything is built. Each is set far above
# every shipped lab (docs/limits.md measures them: the factor is in brackets).
MAX_XML_FILE_BYTES = 1_048_576  # one Lab, Grid or Parameters file, checked before parsing (shipped max 1,496: ×700)
MAX_XML_ELEMENTS = 20_000  # elements of one file, counted while parsing (shipped max 24: ×800)
MAX_BEACONS = 100  # <Beacon> elements of a lab (shipped max 5: ×20)
MAX_TARGETS = 100  # <Target> elements of a lab (shipped max 5: ×20)
MAX_WALLS = 1_000  # wall polygons once the Rows are decoded (shipped max 59: ×17; a 28×14 lab's 13 Rows hold < 600)
MAX_WALL_CORNERS = 4_000  # corners of all walls together, the World's edges (shipped max 236: ×17)
MAX_CORNERS_PER_WALL = 100  # <Corner> elements of one <Wall> (shipped labs have none; a square has 4)
# A Row pattern holds 3 characters per cell column less the last separator (41 for 14 columns,
# §7.2); the seed-c4 files carry up to 3 more (trailing spaces, a '+', a '|'), so one cell's worth
# of characters past the arena is accepted and anything longer (walls far outside it) refused.
ROW_PATTERN_SLACK = 3
MAX_GRID_SLOTS = 100  # <Position> elements of a grid (shipped max 1; the [N] default grid has 5)
MAX_REQUESTS_PER_CYCLE = 1000  # NRequestsPerCycle (shipped 0); a robot has at most 4 + MAX_BEACONS + 3 sensors
MAX_ANGLE_NOISE_DEG = 360.0  # σ of CompassNoise, BeaconNoise, GPSDirNoise (shipped max 5)
MAX_MOTORS_NOISE = 100.0  # σ of MotorsNoise, in % (shipped max 1.5): beyond it a wheel runs backwards half the time
MAX_GPS_LIN_NOISE = MAX_LAB_SIZE  # σ of GPSLinNoise, units (shipped max 0.5)

# --- §8 map files ----------------------------------------------------------------------------
MAP_COLUMNS = 55  # 4 * 14 - 1
MAP_LINES = 27  # 4 * 7 - 1
LINE_MAP_COLUMNS = 49  # §8.5.6: (28 / 2 - 2) * 4 + 1, the line years' linelength
LINE_MAP_LINES = 21  # §8.5.6: (14 / 2 - 2) * 4 + 1, the line years' nlines

# --- §8.6.1 the return graph -----------------------------------------------------------------
REACHABLE_ROBOT_CLEARANCE = 0.999  # reachableRobot: ends and side rays at 0.999·R (§8.6.1)
