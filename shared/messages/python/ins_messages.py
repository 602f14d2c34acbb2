"""INS daemon shared-memory message types, layout version 1, for Python's ctypes.

The Python twin of the Rust crate ``ins-messages`` (shared/messages). The crate's tests
import this module and compare every class's size, alignment and every field's offset,
size and type with the Rust types, and every constant's value: keep the two in step.

Read with the iceoryx2 Python bindings, which take the type name from ``type_name()``
and the size and alignment from ``ctypes``::

    import iceoryx2 as iox2
    import ins_messages as ins

    service = (
        node.service_builder(iox2.ServiceName.new("ins/nav_solution"))
        .publish_subscribe(ins.NavSolution)
        .open()
    )

Validate every field before use: another process wrote it (see docs/messages.md).

Conventions: host times are CLOCK_MONOTONIC in ns, board times in us since board reset,
UTC in ns since the Unix epoch; navigation frame NED, body frame FRD; angles in rad.
Fields named ``_reserved*`` are written as 0 and must be ignored when read; status bits
not defined here likewise. Any layout change bumps LAYOUT_VERSION and every type name.
"""

import ctypes

# ---- Global ---------------------------------------------------------------------------

LAYOUT_VERSION = 1  # also the .vN suffix of every type name
MAX_CHANNELS = 16  # ADC channels in a message, at most

MESSAGE_KIND_RAW_IMU_SAMPLE = 1
MESSAGE_KIND_GNSS_FIX = 2
MESSAGE_KIND_NAV_SOLUTION = 3
MESSAGE_KIND_ACQUISITION_HEALTH = 4
MESSAGE_KIND_ESTIMATOR_HEALTH = 5

# ---- RawImuSample header.status, board_flags --------------------------------------------

RAW_STATUS_TIME_MAPPING_VALID = 1 << 0  # host_time_ns from a locked mapping
RAW_STATUS_TIME_MAPPING_LEARNING = 1 << 1  # mapping still learning
RAW_STATUS_BOARD_INFO_KNOWN = 1 << 2  # volts valid (else all NaN)
RAW_STATUS_AFTER_RESET = 1 << 3  # first sample after a board reset
RAW_STATUS_GAP_BEFORE = 1 << 4  # samples lost just before this one

BOARD_FLAG_OVERRUN = 1 << 0  # ADC conversion lost inside the board
BOARD_FLAG_CLOCK_RESYNC = 1 << 1  # board clock resynchronised
BOARD_FLAG_FIRST_AFTER_RESET = 1 << 2  # first sample after board reset

# ---- GnssFix header.status (validity of each group), fix_type, fix_quality --------------

GNSS_VALID_POSITION = 1 << 0  # lat_rad, lon_rad
GNSS_VALID_HEIGHT_MSL = 1 << 1  # height_msl_m
GNSS_VALID_HEIGHT_ELLIPSOID = 1 << 2  # height_ellipsoid_m, geoid_separation_m
GNSS_VALID_SPEED = 1 << 3  # speed_over_ground_mps
GNSS_VALID_COURSE = 1 << 4  # course_over_ground_rad
GNSS_VALID_VELOCITY_NED = 1 << 5  # vel_ned_mps
GNSS_VALID_SIGMAS = 1 << 6  # sigma_ned_m
GNSS_VALID_UTC_TIME = 1 << 7  # utc_time_of_day_ns
GNSS_VALID_UTC_DATE = 1 << 8  # with UTC_TIME: utc_unix_ns
GNSS_VALID_HDOP = 1 << 9  # hdop
GNSS_VALID_PDOP_VDOP = 1 << 10  # pdop, vdop
GNSS_VALID_BOARD_TIME = 1 << 11  # board_time_us

FIX_TYPE_UNKNOWN = 0
FIX_TYPE_NONE = 1
FIX_TYPE_2D = 2
FIX_TYPE_3D = 3

FIX_QUALITY_INVALID = 0
FIX_QUALITY_GPS = 1
FIX_QUALITY_DGPS = 2
FIX_QUALITY_PPS = 3
FIX_QUALITY_RTK_FIXED = 4
FIX_QUALITY_RTK_FLOAT = 5
FIX_QUALITY_ESTIMATED = 6
FIX_QUALITY_MANUAL = 7
FIX_QUALITY_SIMULATION = 8

# ---- NavSolution header.status, estimator_mode ------------------------------------------

NAV_STATUS_ALIGNED = 1 << 0  # roll and pitch aligned
NAV_STATUS_HEADING_VALID = 1 << 1  # yaw initialised
NAV_STATUS_POSITION_VALID = 1 << 2  # position and NED origin valid
NAV_STATUS_GNSS_AIDED = 1 << 3  # a GNSS position fused (or reset to) within the aiding timeout
NAV_STATUS_DEAD_RECKONING = 1 << 4  # GNSS outage, inertial + constraints
NAV_STATUS_DEGRADED = 1 << 5  # reduced quality, use with care
NAV_STATUS_STANDSTILL = 1 << 6  # vehicle at rest
NAV_STATUS_UTC_VALID = 1 << 7  # utc_unix_ns valid
NAV_STATUS_TIME_LEARNING = 1 << 8  # host time approximate: time mapping learning

ESTIMATOR_MODE_FIXED = 0  # nominal calibration, no primary filter
ESTIMATOR_MODE_OFFSET = 1  # offset estimated
ESTIMATOR_MODE_OFFSET_SENSITIVITY = 2  # offset and sensitivity drift estimated
ESTIMATOR_MODE_JOINT = 3  # no primary filter, the navigation filter estimates sensor errors

# ---- Health -----------------------------------------------------------------------------

PORT_STATE_CLOSED = 0
PORT_STATE_OPENING = 1
PORT_STATE_OPEN = 2
PORT_STATE_STALLED = 3  # open, no byte within the timeout
PORT_STATE_ERROR = 4  # last open/read failed, reopen pending

CLOCK_STATE_NONE = 0
CLOCK_STATE_LEARNING = 1
CLOCK_STATE_LOCKED = 2

DATA_AGE_NEVER = 0xFFFF_FFFF_FFFF_FFFF  # imu_data_age_ns, gnss_data_age_ns: no data yet

ACQ_STATUS_IMU_STALE = 1 << 0
ACQ_STATUS_GNSS_STALE = 1 << 1
ACQ_STATUS_RECORDING = 1 << 2
ACQ_STATUS_REPLAY = 1 << 3

FILTER_STATE_WAITING = 0
FILTER_STATE_ALIGNING = 1
FILTER_STATE_NAVIGATING = 2
FILTER_STATE_RECOVERING = 3

EST_STATUS_GNSS_UPDATE_SEEN = 1 << 0  # last_gnss_* valid
EST_STATUS_LAST_GNSS_REJECTED = 1 << 1  # last GNSS update failed its gate


class MessageHeader(ctypes.Structure):
    """The first field of every message."""

    _fields_ = [
        ("seq", ctypes.c_uint64),  # per-publisher counter, +1 per message
        ("host_time_ns", ctypes.c_uint64),  # time of validity, host monotonic, ns
        ("publish_host_time_ns", ctypes.c_uint64),  # publish time, host monotonic, ns
        ("status", ctypes.c_uint32),  # status bits of the message type
        ("message_kind", ctypes.c_uint16),  # MESSAGE_KIND_*
        ("layout_version", ctypes.c_uint16),  # LAYOUT_VERSION of the writer
    ]

    @staticmethod
    def type_name() -> str:
        """iceoryx2 type name, the same as the Rust type's."""
        return "ins::MessageHeader.v1"


class RawImuSample(ctypes.Structure):
    """One SAMPLE frame of the DSP board, with its time on the host's clock."""

    _fields_ = [
        ("header", MessageHeader),
        ("board_time_us", ctypes.c_uint64),  # board time of the conversion, us
        ("board_seq", ctypes.c_uint32),  # frame seq on the wire
        ("channel_count", ctypes.c_uint8),  # 1..16
        ("_reserved0", ctypes.c_uint8),
        ("board_flags", ctypes.c_uint16),  # BOARD_FLAG_*
        ("saturated_mask", ctypes.c_uint16),  # bit i: channel i at an ADC rail
        ("invalid_code_mask", ctypes.c_uint16),  # bit i: code out of range, volts NaN
        ("_reserved1", ctypes.c_uint32),
        ("volts", ctypes.c_double * MAX_CHANNELS),  # channel voltage, V
        ("codes", ctypes.c_int32 * MAX_CHANNELS),  # channel ADC code
    ]

    @staticmethod
    def type_name() -> str:
        """iceoryx2 type name, the same as the Rust type's."""
        return "ins::RawImuSample.v1"


class GnssFix(ctypes.Structure):
    """A GNSS fix; header.status says which groups of fields are valid."""

    _fields_ = [
        ("header", MessageHeader),  # host_time_ns: time of validity of the fix
        ("host_receive_time_ns", ctypes.c_uint64),  # last sentence received, ns
        ("board_time_us", ctypes.c_uint64),  # time of validity, board, us
        ("utc_unix_ns", ctypes.c_int64),  # UTC of the fix, ns since Unix epoch
        ("utc_time_of_day_ns", ctypes.c_uint64),  # UTC time of day, ns since 00:00
        ("lat_rad", ctypes.c_double),  # WGS-84 latitude, rad
        ("lon_rad", ctypes.c_double),  # WGS-84 longitude, rad
        ("height_ellipsoid_m", ctypes.c_double),  # above WGS-84 ellipsoid, m
        ("height_msl_m", ctypes.c_double),  # above mean sea level, m
        ("geoid_separation_m", ctypes.c_double),  # geoid above ellipsoid, m
        ("speed_over_ground_mps", ctypes.c_double),  # m/s
        ("course_over_ground_rad", ctypes.c_double),  # from true north, clockwise, rad
        ("vel_ned_mps", ctypes.c_double * 3),  # north, east, down, m/s
        ("sigma_ned_m", ctypes.c_double * 3),  # position std dev N, E, D, m
        ("hdop", ctypes.c_float),
        ("pdop", ctypes.c_float),
        ("vdop", ctypes.c_float),
        ("fix_quality", ctypes.c_uint8),  # FIX_QUALITY_*
        ("fix_type", ctypes.c_uint8),  # FIX_TYPE_*
        ("satellites_used", ctypes.c_uint8),
        ("_reserved0", ctypes.c_uint8),
    ]

    @staticmethod
    def type_name() -> str:
        """iceoryx2 type name, the same as the Rust type's."""
        return "ins::GnssFix.v1"


class NavSolution(ctypes.Structure):
    """Navigation solution: NED nav frame, FRD body frame."""

    _fields_ = [
        ("header", MessageHeader),  # host_time_ns: time of validity
        ("board_time_us", ctypes.c_uint64),  # time of validity, board, us
        ("utc_unix_ns", ctypes.c_int64),  # UTC of validity, ns (NAV_STATUS_UTC_VALID)
        ("lat_rad", ctypes.c_double),  # WGS-84 latitude, rad
        ("lon_rad", ctypes.c_double),  # WGS-84 longitude, rad
        ("height_m", ctypes.c_double),  # WGS-84 ellipsoidal height, m
        ("origin_lat_rad", ctypes.c_double),  # NED origin latitude, rad
        ("origin_lon_rad", ctypes.c_double),  # NED origin longitude, rad
        ("origin_height_m", ctypes.c_double),  # NED origin height, m
        ("pos_ned_m", ctypes.c_double * 3),  # position from the origin, NED, m
        ("vel_ned_mps", ctypes.c_double * 3),  # velocity NED, m/s
        ("q_nav_from_body", ctypes.c_double * 4),  # [w, x, y, z], FRD body -> NED
        ("roll_rad", ctypes.c_double),
        ("pitch_rad", ctypes.c_double),
        ("yaw_rad", ctypes.c_double),  # from true north, clockwise
        ("angular_rate_body_radps", ctypes.c_double * 3),  # corrected, FRD, rad/s
        ("specific_force_body_mps2", ctypes.c_double * 3),  # corrected, FRD, m/s^2
        ("pos_ned_var_m2", ctypes.c_double * 3),  # variance, m^2
        ("vel_ned_var_m2ps2", ctypes.c_double * 3),  # variance, m^2/s^2
        ("attitude_var_rad2", ctypes.c_double * 3),  # variance about N, E, D, rad^2
        ("offset_v", ctypes.c_double * MAX_CHANNELS),  # offset b, V
        ("offset_sigma_v", ctypes.c_double * MAX_CHANNELS),  # std dev of b, V
        ("sensitivity_drift_v_per_unit", ctypes.c_double * MAX_CHANNELS),  # dk
        ("sensitivity_drift_sigma_v_per_unit", ctypes.c_double * MAX_CHANNELS),
        ("dead_reckoning_s", ctypes.c_double),  # since last GNSS position used, s
        ("offset_observable_mask", ctypes.c_uint16),  # bit i: b observable
        ("sensitivity_observable_mask", ctypes.c_uint16),  # bit i: dk observable
        ("channel_count", ctypes.c_uint8),  # 1..16
        ("estimator_mode", ctypes.c_uint8),  # ESTIMATOR_MODE_*
        ("_reserved0", ctypes.c_uint16),
    ]

    @staticmethod
    def type_name() -> str:
        """iceoryx2 type name, the same as the Rust type's."""
        return "ins::NavSolution.v1"


class DspCounters(ctypes.Structure):
    """Counters of the DSP-board frame decoder, as ins_wire::DecoderCounters."""

    _fields_ = [
        ("bytes", ctypes.c_uint64),
        ("frames", ctypes.c_uint64),
        ("sample_frames", ctypes.c_uint64),
        ("board_info_frames", ctypes.c_uint64),
        ("header_crc_errors", ctypes.c_uint64),
        ("frame_crc_errors", ctypes.c_uint64),
        ("length_errors", ctypes.c_uint64),
        ("version_errors", ctypes.c_uint64),
        ("bytes_discarded", ctypes.c_uint64),
        ("lost_frames", ctypes.c_uint64),
        ("duplicate_frames", ctypes.c_uint64),
        ("board_resets", ctypes.c_uint64),
        ("malformed_frames", ctypes.c_uint64),
        ("code_range_errors", ctypes.c_uint64),
        ("truncated_frames", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        """iceoryx2 type name, the same as the Rust type's."""
        return "ins::DspCounters.v1"


class NmeaCounters(ctypes.Structure):
    """Counters of the NMEA reader, as ins_nmea::NmeaCounters."""

    _fields_ = [
        ("bytes_received", ctypes.c_uint64),
        ("bytes_discarded", ctypes.c_uint64),
        ("lines", ctypes.c_uint64),  # accepted + every rejection counter
        ("gga", ctypes.c_uint64),
        ("rmc", ctypes.c_uint64),
        ("vtg", ctypes.c_uint64),
        ("gsa", ctypes.c_uint64),
        ("gst", ctypes.c_uint64),
        ("checksum_errors", ctypes.c_uint64),
        ("missing_checksum", ctypes.c_uint64),
        ("malformed", ctypes.c_uint64),
        ("unsupported_sentence", ctypes.c_uint64),
        ("unsupported_talker", ctypes.c_uint64),
        ("overlong_lines", ctypes.c_uint64),  # longer than 128 bytes
        ("interrupted_lines", ctypes.c_uint64),  # cut off by a new '$'
    ]

    @staticmethod
    def type_name() -> str:
        """iceoryx2 type name, the same as the Rust type's."""
        return "ins::NmeaCounters.v1"


class PortHealth(ctypes.Structure):
    """State of one serial port."""

    _fields_ = [
        ("bytes_received", ctypes.c_uint64),
        ("errors", ctypes.c_uint64),
        ("reopens", ctypes.c_uint64),
        ("last_errno", ctypes.c_int32),  # OS error of the last error, 0 if none
        ("state", ctypes.c_uint8),  # PORT_STATE_*
        ("_reserved0", ctypes.c_uint8),
        ("_reserved1", ctypes.c_uint16),
    ]

    @staticmethod
    def type_name() -> str:
        """iceoryx2 type name, the same as the Rust type's."""
        return "ins::PortHealth.v1"


class ClockMappingHealth(ctypes.Structure):
    """Quality of the board -> host time mapping."""

    _fields_ = [
        ("offset_ns", ctypes.c_int64),  # host_time_ns - 1000 * board_time_us
        ("drift_ppm", ctypes.c_double),  # host rate per board rate - 1, ppm
        ("residual_jitter_ns", ctypes.c_double),  # RMS residual, ns
        ("resets", ctypes.c_uint64),  # times the mapping started again
        ("samples_in_window", ctypes.c_uint32),
        ("state", ctypes.c_uint8),  # CLOCK_STATE_*
        ("_reserved0", ctypes.c_uint8),
        ("_reserved1", ctypes.c_uint16),
    ]

    @staticmethod
    def type_name() -> str:
        """iceoryx2 type name, the same as the Rust type's."""
        return "ins::ClockMappingHealth.v1"


class AcquisitionHealth(ctypes.Structure):
    """Health of the acquisition process."""

    _fields_ = [
        ("header", MessageHeader),  # host_time_ns: when the counters were read
        ("dsp", DspCounters),
        ("nmea", NmeaCounters),
        ("imu_port", PortHealth),
        ("gnss_port", PortHealth),
        ("clock", ClockMappingHealth),
        ("imu_data_age_ns", ctypes.c_uint64),  # DATA_AGE_NEVER if none yet
        ("gnss_data_age_ns", ctypes.c_uint64),  # DATA_AGE_NEVER if none yet
    ]

    @staticmethod
    def type_name() -> str:
        """iceoryx2 type name, the same as the Rust type's."""
        return "ins::AcquisitionHealth.v1"


class EstimatorHealth(ctypes.Structure):
    """Health of the estimator process."""

    _fields_ = [
        ("header", MessageHeader),  # host_time_ns: validity of the last sample
        ("samples_processed", ctypes.c_uint64),
        ("gnss_fixes", ctypes.c_uint64),
        ("updates_accepted", ctypes.c_uint64),
        ("updates_rejected", ctypes.c_uint64),
        ("filter_resets", ctypes.c_uint64),
        ("nan_guard_trips", ctypes.c_uint64),
        ("covariance_repairs", ctypes.c_uint64),
        ("time_gaps", ctypes.c_uint64),
        ("time_duplicates", ctypes.c_uint64),
        ("time_backwards", ctypes.c_uint64),
        ("last_gnss_board_time_us", ctypes.c_uint64),
        ("processing_last_ns", ctypes.c_uint64),
        ("processing_max_ns", ctypes.c_uint64),
        ("latency_last_ns", ctypes.c_uint64),
        ("last_gnss_pos_test_ratio", ctypes.c_double),
        ("last_gnss_vel_test_ratio", ctypes.c_double),
        ("filter_state", ctypes.c_uint8),  # FILTER_STATE_*
        ("estimator_mode", ctypes.c_uint8),  # ESTIMATOR_MODE_*
        ("_reserved0", ctypes.c_uint16),
        ("_reserved1", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        """iceoryx2 type name, the same as the Rust type's."""
        return "ins::EstimatorHealth.v1"
