/*
 * INS daemon shared-memory message types, layout version 1: the C11 / C++17 twin of the
 * Rust crate `ins-messages` (shared/messages). The crate's tests compile this header
 * and compare every struct's size, alignment and every field's offset, size and type
 * with the Rust types, and every constant's value: keep the two in step.
 *
 * Read with iceoryx2's C or C++ bindings: the payload type name is the struct's
 * INS_*_TYPE_NAME (C: iox2_service_builder_pub_sub_set_payload_type_details with
 * sizeof and alignof; C++: the struct's IOX2_TYPE_NAME member is picked up by
 * publish_subscribe<T>()). Validate every field before use: another process wrote it
 * (see docs/messages.md, "Reading the messages").
 *
 * Conventions: times on the host are CLOCK_MONOTONIC in ns, board times in us since
 * board reset, UTC in ns since the Unix epoch; navigation frame NED (north, east, down),
 * body frame FRD (forward, right, down); angles in rad. Fields named _reserved* are
 * written as 0 and must be ignored when read; status bits not defined here likewise.
 * Any layout change bumps INS_LAYOUT_VERSION and every type name.
 *
 * Format rule (the tests parse it): one field per line, no bit-fields.
 */
#pragma once

#include <stdint.h>

#ifdef __cplusplus
#define INS_STATIC_ASSERT(cond, msg) static_assert(cond, msg)
#define INS_ALIGNOF(type) alignof(type)
#else
#define INS_STATIC_ASSERT(cond, msg) _Static_assert(cond, msg)
#define INS_ALIGNOF(type) _Alignof(type)
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Global --------------------------------------------------------------------- */

#define INS_LAYOUT_VERSION 1u /* also the .vN suffix of every type name */
#define INS_MAX_CHANNELS 16u  /* ADC channels in a message, at most */

#define INS_MESSAGE_KIND_RAW_IMU_SAMPLE 1u
#define INS_MESSAGE_KIND_GNSS_FIX 2u
#define INS_MESSAGE_KIND_NAV_SOLUTION 3u
#define INS_MESSAGE_KIND_ACQUISITION_HEALTH 4u
#define INS_MESSAGE_KIND_ESTIMATOR_HEALTH 5u

/* ---- MessageHeader: the first field of every message ----------------------------- */

#define INS_MESSAGE_HEADER_TYPE_NAME "ins::MessageHeader.v1"

typedef struct ins_message_header {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = INS_MESSAGE_HEADER_TYPE_NAME;
#endif
    uint64_t seq;                  // per-publisher counter, +1 per message: gaps = missed
    uint64_t host_time_ns;         // time of validity, host CLOCK_MONOTONIC, ns
    uint64_t publish_host_time_ns; // publish time, host CLOCK_MONOTONIC, ns
    uint32_t status;               // status bits of the message type
    uint16_t message_kind;         // INS_MESSAGE_KIND_*
    uint16_t layout_version;       // INS_LAYOUT_VERSION of the writer
} ins_message_header_t;

/* ---- RawImuSample ---------------------------------------------------------------- */

#define INS_RAW_IMU_SAMPLE_TYPE_NAME "ins::RawImuSample.v1"

/* header.status */
#define INS_RAW_STATUS_TIME_MAPPING_VALID 0x00000001u    // host_time_ns from a locked mapping
#define INS_RAW_STATUS_TIME_MAPPING_LEARNING 0x00000002u // mapping still learning
#define INS_RAW_STATUS_BOARD_INFO_KNOWN 0x00000004u      // volts valid (else all NaN)
#define INS_RAW_STATUS_AFTER_RESET 0x00000008u           // first sample after a board reset
#define INS_RAW_STATUS_GAP_BEFORE 0x00000010u            // samples lost just before this one
/* board_flags, as on the wire */
#define INS_BOARD_FLAG_OVERRUN 0x0001u           // ADC conversion lost inside the board
#define INS_BOARD_FLAG_CLOCK_RESYNC 0x0002u      // board clock resynchronised
#define INS_BOARD_FLAG_FIRST_AFTER_RESET 0x0004u // first sample after board reset

typedef struct ins_raw_imu_sample {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = INS_RAW_IMU_SAMPLE_TYPE_NAME;
#endif
    ins_message_header_t header;
    uint64_t board_time_us;             // board time of the conversion, us since reset
    uint32_t board_seq;                 // frame seq on the wire
    uint8_t channel_count;              // 1..16
    uint8_t _reserved0;                 // 0, ignore
    uint16_t board_flags;               // INS_BOARD_FLAG_*
    uint16_t saturated_mask;            // bit i: channel i at an ADC rail
    uint16_t invalid_code_mask;         // bit i: channel i code out of range, volts NaN
    uint32_t _reserved1;                // 0, ignore
    double volts[INS_MAX_CHANNELS];     // channel voltage, V
    int32_t codes[INS_MAX_CHANNELS];    // channel ADC code as received
} ins_raw_imu_sample_t;

/* ---- GnssFix --------------------------------------------------------------------- */

#define INS_GNSS_FIX_TYPE_NAME "ins::GnssFix.v1"

/* header.status: validity of each group of fields */
#define INS_GNSS_VALID_POSITION 0x00000001u         // lat_rad, lon_rad
#define INS_GNSS_VALID_HEIGHT_MSL 0x00000002u       // height_msl_m
#define INS_GNSS_VALID_HEIGHT_ELLIPSOID 0x00000004u // height_ellipsoid_m, geoid_separation_m
#define INS_GNSS_VALID_SPEED 0x00000008u            // speed_over_ground_mps
#define INS_GNSS_VALID_COURSE 0x00000010u           // course_over_ground_rad
#define INS_GNSS_VALID_VELOCITY_NED 0x00000020u     // vel_ned_mps
#define INS_GNSS_VALID_SIGMAS 0x00000040u           // sigma_ned_m
#define INS_GNSS_VALID_UTC_TIME 0x00000080u         // utc_time_of_day_ns
#define INS_GNSS_VALID_UTC_DATE 0x00000100u         // with UTC_TIME: utc_unix_ns
#define INS_GNSS_VALID_HDOP 0x00000200u             // hdop
#define INS_GNSS_VALID_PDOP_VDOP 0x00000400u        // pdop, vdop
#define INS_GNSS_VALID_BOARD_TIME 0x00000800u       // board_time_us
/* fix_type (GSA mode) */
#define INS_FIX_TYPE_UNKNOWN 0u
#define INS_FIX_TYPE_NONE 1u
#define INS_FIX_TYPE_2D 2u
#define INS_FIX_TYPE_3D 3u
/* fix_quality (GGA) */
#define INS_FIX_QUALITY_INVALID 0u
#define INS_FIX_QUALITY_GPS 1u
#define INS_FIX_QUALITY_DGPS 2u
#define INS_FIX_QUALITY_PPS 3u
#define INS_FIX_QUALITY_RTK_FIXED 4u
#define INS_FIX_QUALITY_RTK_FLOAT 5u
#define INS_FIX_QUALITY_ESTIMATED 6u
#define INS_FIX_QUALITY_MANUAL 7u
#define INS_FIX_QUALITY_SIMULATION 8u

typedef struct ins_gnss_fix {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = INS_GNSS_FIX_TYPE_NAME;
#endif
    ins_message_header_t header;   // host_time_ns: time of validity of the fix
    uint64_t host_receive_time_ns; // epoch's last sentence received, host monotonic, ns
    uint64_t board_time_us;        // time of validity on the board timeline, us
    int64_t utc_unix_ns;           // UTC of the fix, ns since Unix epoch
    uint64_t utc_time_of_day_ns;   // UTC time of day, ns since 00:00
    double lat_rad;                // WGS-84 latitude, rad, north positive
    double lon_rad;                // WGS-84 longitude, rad, east positive
    double height_ellipsoid_m;     // above WGS-84 ellipsoid, m
    double height_msl_m;           // above mean sea level, m
    double geoid_separation_m;     // geoid above ellipsoid, m
    double speed_over_ground_mps;  // m/s, >= 0
    double course_over_ground_rad; // from true north, clockwise, rad, [0, 2 pi]
    double vel_ned_mps[3];         // north, east, down, m/s
    double sigma_ned_m[3];         // position std dev north, east, down, m (GST)
    float hdop;                    // horizontal DOP
    float pdop;                    // position DOP
    float vdop;                    // vertical DOP
    uint8_t fix_quality;           // INS_FIX_QUALITY_*
    uint8_t fix_type;              // INS_FIX_TYPE_*
    uint8_t satellites_used;       // satellites in the fix
    uint8_t _reserved0;            // 0, ignore
} ins_gnss_fix_t;

/* ---- NavSolution ----------------------------------------------------------------- */

#define INS_NAV_SOLUTION_TYPE_NAME "ins::NavSolution.v1"

/* header.status */
#define INS_NAV_STATUS_ALIGNED 0x00000001u        // roll and pitch aligned
#define INS_NAV_STATUS_HEADING_VALID 0x00000002u  // yaw initialised
#define INS_NAV_STATUS_POSITION_VALID 0x00000004u // position and NED origin valid
#define INS_NAV_STATUS_GNSS_AIDED 0x00000008u     // a GNSS position fused (or reset to) within the aiding timeout
#define INS_NAV_STATUS_DEAD_RECKONING 0x00000010u // GNSS outage, inertial + constraints
#define INS_NAV_STATUS_DEGRADED 0x00000020u       // reduced quality, use with care
#define INS_NAV_STATUS_STANDSTILL 0x00000040u     // vehicle at rest
#define INS_NAV_STATUS_UTC_VALID 0x00000080u      // utc_unix_ns valid
#define INS_NAV_STATUS_TIME_LEARNING 0x00000100u  // host time approximate: time mapping learning
/* estimator_mode */
#define INS_ESTIMATOR_MODE_FIXED 0u              // nominal calibration, no primary filter
#define INS_ESTIMATOR_MODE_OFFSET 1u             // offset estimated
#define INS_ESTIMATOR_MODE_OFFSET_SENSITIVITY 2u // offset and sensitivity drift estimated
#define INS_ESTIMATOR_MODE_JOINT 3u              // navigation filter estimates sensor errors

typedef struct ins_nav_solution {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = INS_NAV_SOLUTION_TYPE_NAME;
#endif
    ins_message_header_t header;                          // host_time_ns: time of validity
    uint64_t board_time_us;                               // time of validity, board, us
    int64_t utc_unix_ns;                                  // UTC of validity, ns
    double lat_rad;                                       // WGS-84 latitude, rad
    double lon_rad;                                       // WGS-84 longitude, rad
    double height_m;                                      // WGS-84 ellipsoidal height, m
    double origin_lat_rad;                                // NED origin latitude, rad
    double origin_lon_rad;                                // NED origin longitude, rad
    double origin_height_m;                               // NED origin height, m
    double pos_ned_m[3];                                  // position from origin, NED, m
    double vel_ned_mps[3];                                // velocity NED, m/s
    double q_nav_from_body[4];                            // [w, x, y, z], FRD body -> NED
    double roll_rad;                                      // rad, [-pi, pi]
    double pitch_rad;                                     // rad, [-pi/2, pi/2]
    double yaw_rad;                                       // from true north, rad, [-pi, pi]
    double angular_rate_body_radps[3];                    // corrected, FRD, rad/s
    double specific_force_body_mps2[3];                   // corrected, FRD, m/s^2
    double pos_ned_var_m2[3];                             // variance, m^2
    double vel_ned_var_m2ps2[3];                          // variance, m^2/s^2
    double attitude_var_rad2[3];                          // variance about N, E, D, rad^2
    double offset_v[INS_MAX_CHANNELS];                    // offset b, V
    double offset_sigma_v[INS_MAX_CHANNELS];              // std dev of b, V
    double sensitivity_drift_v_per_unit[INS_MAX_CHANNELS];       // dk, V per SI unit
    double sensitivity_drift_sigma_v_per_unit[INS_MAX_CHANNELS]; // std dev of dk
    double dead_reckoning_s;                              // since last GNSS position used, s
    uint16_t offset_observable_mask;                      // bit i: b of channel i observable
    uint16_t sensitivity_observable_mask;                 // bit i: dk of channel i observable
    uint8_t channel_count;                                // 1..16
    uint8_t estimator_mode;                               // INS_ESTIMATOR_MODE_*
    uint16_t _reserved0;                                  // 0, ignore
} ins_nav_solution_t;

/* ---- Health ---------------------------------------------------------------------- */

#define INS_DSP_COUNTERS_TYPE_NAME "ins::DspCounters.v1"
#define INS_NMEA_COUNTERS_TYPE_NAME "ins::NmeaCounters.v1"
#define INS_PORT_HEALTH_TYPE_NAME "ins::PortHealth.v1"
#define INS_CLOCK_MAPPING_HEALTH_TYPE_NAME "ins::ClockMappingHealth.v1"
#define INS_ACQUISITION_HEALTH_TYPE_NAME "ins::AcquisitionHealth.v1"
#define INS_ESTIMATOR_HEALTH_TYPE_NAME "ins::EstimatorHealth.v1"

/* ins_port_health_t.state */
#define INS_PORT_STATE_CLOSED 0u
#define INS_PORT_STATE_OPENING 1u
#define INS_PORT_STATE_OPEN 2u
#define INS_PORT_STATE_STALLED 3u // open, no byte within the timeout
#define INS_PORT_STATE_ERROR 4u   // last open/read failed, reopen pending
/* ins_clock_mapping_health_t.state */
#define INS_CLOCK_STATE_NONE 0u
#define INS_CLOCK_STATE_LEARNING 1u
#define INS_CLOCK_STATE_LOCKED 2u
/* imu_data_age_ns, gnss_data_age_ns: no data yet */
#define INS_DATA_AGE_NEVER 0xFFFFFFFFFFFFFFFFull
/* ins_acquisition_health_t header.status */
#define INS_ACQ_STATUS_IMU_STALE 0x00000001u
#define INS_ACQ_STATUS_GNSS_STALE 0x00000002u
#define INS_ACQ_STATUS_RECORDING 0x00000004u
#define INS_ACQ_STATUS_REPLAY 0x00000008u
/* ins_estimator_health_t.filter_state */
#define INS_FILTER_STATE_WAITING 0u
#define INS_FILTER_STATE_ALIGNING 1u
#define INS_FILTER_STATE_NAVIGATING 2u
#define INS_FILTER_STATE_RECOVERING 3u
/* ins_estimator_health_t header.status */
#define INS_EST_STATUS_GNSS_UPDATE_SEEN 0x00000001u   // last_gnss_* valid
#define INS_EST_STATUS_LAST_GNSS_REJECTED 0x00000002u // last GNSS update failed its gate

/* Mirrors ins_wire::DecoderCounters field for field. */
typedef struct ins_dsp_counters {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = INS_DSP_COUNTERS_TYPE_NAME;
#endif
    uint64_t bytes;             // bytes fed to the decoder
    uint64_t frames;            // valid frames, all types (sample+board_info+malformed+duplicate)
    uint64_t sample_frames;     // well-formed SAMPLE frames delivered
    uint64_t board_info_frames; // well-formed BOARD_INFO frames delivered
    uint64_t header_crc_errors; // header CRC failed
    uint64_t frame_crc_errors;  // header held, frame CRC failed
    uint64_t length_errors;     // len > 240
    uint64_t version_errors;    // version other than 1
    uint64_t bytes_discarded;   // bytes not in any valid frame
    uint64_t lost_frames;       // missing by seq
    uint64_t duplicate_frames;  // repeated seq, dropped
    uint64_t board_resets;      // board resets detected
    uint64_t malformed_frames;  // valid CRC, content breaks the protocol
    uint64_t code_range_errors; // codes outside the ADC range
    uint64_t truncated_frames;  // header held, stream ended inside the frame
} ins_dsp_counters_t;

/* Mirrors ins_nmea::NmeaCounters field for field. */
typedef struct ins_nmea_counters {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = INS_NMEA_COUNTERS_TYPE_NAME;
#endif
    uint64_t bytes_received;       // bytes received from the GNSS line
    uint64_t bytes_discarded;      // bytes not in an accepted sentence, CR/LF aside
    uint64_t lines;                // lines seen: accepted + every rejection counter
    uint64_t gga;                  // GGA accepted
    uint64_t rmc;                  // RMC accepted
    uint64_t vtg;                  // VTG accepted
    uint64_t gsa;                  // GSA accepted
    uint64_t gst;                  // GST accepted
    uint64_t checksum_errors;      // wrong or unreadable checksum
    uint64_t missing_checksum;     // no checksum
    uint64_t malformed;            // bad bytes, address or fields
    uint64_t unsupported_sentence; // sentence type not read
    uint64_t unsupported_talker;   // talker ID not accepted
    uint64_t overlong_lines;       // longer than 128 bytes, dropped
    uint64_t interrupted_lines;    // cut off by a new '$', dropped
} ins_nmea_counters_t;

typedef struct ins_port_health {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = INS_PORT_HEALTH_TYPE_NAME;
#endif
    uint64_t bytes_received; // bytes read from the port
    uint64_t errors;         // open and read errors
    uint64_t reopens;        // reopens after an error or stall
    int32_t last_errno;      // OS error of the last error, 0 if none
    uint8_t state;           // INS_PORT_STATE_*
    uint8_t _reserved0;      // 0, ignore
    uint16_t _reserved1;     // 0, ignore
} ins_port_health_t;

typedef struct ins_clock_mapping_health {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = INS_CLOCK_MAPPING_HEALTH_TYPE_NAME;
#endif
    int64_t offset_ns;         // host_time_ns - 1000 * board_time_us at the latest sample
    double drift_ppm;          // host rate per board rate - 1, ppm
    double residual_jitter_ns; // RMS of receive-time residuals, ns
    uint64_t resets;           // times the mapping started again
    uint32_t samples_in_window; // samples in the mapping's window
    uint8_t state;             // INS_CLOCK_STATE_*
    uint8_t _reserved0;        // 0, ignore
    uint16_t _reserved1;       // 0, ignore
} ins_clock_mapping_health_t;

typedef struct ins_acquisition_health {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = INS_ACQUISITION_HEALTH_TYPE_NAME;
#endif
    ins_message_header_t header;      // host_time_ns: when the counters were read
    ins_dsp_counters_t dsp;           // DSP frame decoder
    ins_nmea_counters_t nmea;         // NMEA reader
    ins_port_health_t imu_port;       // DSP board serial port
    ins_port_health_t gnss_port;      // GNSS receiver serial port
    ins_clock_mapping_health_t clock; // board -> host time mapping
    uint64_t imu_data_age_ns;         // since last raw sample, ns (INS_DATA_AGE_NEVER)
    uint64_t gnss_data_age_ns;        // since last GNSS fix, ns (INS_DATA_AGE_NEVER)
} ins_acquisition_health_t;

typedef struct ins_estimator_health {
#ifdef __cplusplus
    static constexpr const char* IOX2_TYPE_NAME = INS_ESTIMATOR_HEALTH_TYPE_NAME;
#endif
    ins_message_header_t header;      // host_time_ns: validity of the last sample processed
    uint64_t samples_processed;       // raw samples processed
    uint64_t gnss_fixes;              // GNSS fixes received
    uint64_t updates_accepted;        // aiding updates passed their gate
    uint64_t updates_rejected;        // aiding updates rejected by their gate
    uint64_t filter_resets;           // filter resets, any cause
    uint64_t nan_guard_trips;         // NaN/Inf found in state or covariance
    uint64_t covariance_repairs;      // covariance symmetrised / made positive definite
    uint64_t time_gaps;               // sample-time gaps over the limit
    uint64_t time_duplicates;         // same time as the previous sample, dropped
    uint64_t time_backwards;          // time went backwards, dropped
    uint64_t last_gnss_board_time_us; // board time of the last GNSS update, us
    uint64_t processing_last_ns;      // processing time of the last sample, ns
    uint64_t processing_max_ns;       // largest processing time since start, ns
    uint64_t latency_last_ns;         // publish minus validity of the last solution, ns
    double last_gnss_pos_test_ratio;  // NIS over gate of the last GNSS position update
    double last_gnss_vel_test_ratio;  // NIS over gate of the last GNSS velocity update
    uint8_t filter_state;             // INS_FILTER_STATE_*
    uint8_t estimator_mode;           // INS_ESTIMATOR_MODE_*
    uint16_t _reserved0;              // 0, ignore
    uint32_t _reserved1;              // 0, ignore
} ins_estimator_health_t;

#ifdef __cplusplus
} /* extern "C" */
#endif

/* Sizes and alignments: the Rust crate's tests check every field as well. */
INS_STATIC_ASSERT(sizeof(ins_message_header_t) == 32, "ins_message_header_t size");
INS_STATIC_ASSERT(sizeof(ins_raw_imu_sample_t) == 248, "ins_raw_imu_sample_t size");
INS_STATIC_ASSERT(sizeof(ins_gnss_fix_t) == 184, "ins_gnss_fix_t size");
INS_STATIC_ASSERT(sizeof(ins_nav_solution_t) == 848, "ins_nav_solution_t size");
INS_STATIC_ASSERT(sizeof(ins_dsp_counters_t) == 120, "ins_dsp_counters_t size");
INS_STATIC_ASSERT(sizeof(ins_nmea_counters_t) == 120, "ins_nmea_counters_t size");
INS_STATIC_ASSERT(sizeof(ins_port_health_t) == 32, "ins_port_health_t size");
INS_STATIC_ASSERT(sizeof(ins_clock_mapping_health_t) == 40, "ins_clock_mapping_health_t size");
INS_STATIC_ASSERT(sizeof(ins_acquisition_health_t) == 392, "ins_acquisition_health_t size");
INS_STATIC_ASSERT(sizeof(ins_estimator_health_t) == 168, "ins_estimator_health_t size");
INS_STATIC_ASSERT(INS_ALIGNOF(ins_message_header_t) == 8, "ins_message_header_t alignment");
INS_STATIC_ASSERT(INS_ALIGNOF(ins_raw_imu_sample_t) == 8, "ins_raw_imu_sample_t alignment");
INS_STATIC_ASSERT(INS_ALIGNOF(ins_gnss_fix_t) == 8, "ins_gnss_fix_t alignment");
INS_STATIC_ASSERT(INS_ALIGNOF(ins_nav_solution_t) == 8, "ins_nav_solution_t alignment");
INS_STATIC_ASSERT(INS_ALIGNOF(ins_dsp_counters_t) == 8, "ins_dsp_counters_t alignment");
INS_STATIC_ASSERT(INS_ALIGNOF(ins_nmea_counters_t) == 8, "ins_nmea_counters_t alignment");
INS_STATIC_ASSERT(INS_ALIGNOF(ins_port_health_t) == 8, "ins_port_health_t alignment");
INS_STATIC_ASSERT(INS_ALIGNOF(ins_clock_mapping_health_t) == 8,
                  "ins_clock_mapping_health_t alignment");
INS_STATIC_ASSERT(INS_ALIGNOF(ins_acquisition_health_t) == 8,
                  "ins_acquisition_health_t alignment");
INS_STATIC_ASSERT(INS_ALIGNOF(ins_estimator_health_t) == 8, "ins_estimator_health_t alignment");
