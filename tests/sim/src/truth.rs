//! The true state of the simulated vehicle and IMU at one instant: what every model downstream
//! (sensors, GNSS receiver, truth file, evaluation) is derived from.

/// The truth at one instant of true time.
///
/// Frames: NED is the local-level navigation frame at the IMU (north, east, down); the body
/// frame is the IMU's FRD (x forward, y right, z down), which the installation's mounting
/// rotation relates to the vehicle frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthState {
    /// True time since the start of the simulation, s. The board's clock drifts from it.
    pub t_s: f64,
    /// Geodetic latitude of the IMU (WGS-84), rad.
    pub lat_rad: f64,
    /// Longitude of the IMU, rad, east positive.
    pub lon_rad: f64,
    /// Height of the IMU above the WGS-84 ellipsoid, m.
    pub height_m: f64,
    /// Velocity of the IMU relative to the Earth, in NED, m/s.
    pub vel_ned_mps: [f64; 3],
    /// Attitude: the unit quaternion `[w, x, y, z]` that rotates body-frame vectors into NED
    /// (`v_ned = q ⊗ v_body ⊗ q*`).
    pub q_nav_from_body: [f64; 4],
    /// Roll of the body frame (ZYX Euler), rad.
    pub roll_rad: f64,
    /// Pitch of the body frame (ZYX Euler), rad.
    pub pitch_rad: f64,
    /// Yaw (heading) of the body frame (ZYX Euler), rad, from north towards east.
    pub yaw_rad: f64,
    /// Angular rate of the body frame relative to inertial space, in body axes (ω_ib^b): what
    /// an ideal gyro triad reads, Earth rate and transport rate included, rad/s.
    pub rate_body_radps: [f64; 3],
    /// Specific force in body axes (f^b = a − g): what an ideal accelerometer triad reads, m/s².
    /// At rest and level it is about `[0, 0, −9.8]`.
    pub specific_force_body_mps2: [f64; 3],
    /// Distance the vehicle's reference point (the rear axle's centre) has travelled along its
    /// track, m (drives the wheel-pulse counter).
    pub distance_m: f64,
    /// Temperature of the sensors, °C.
    pub temperature_c: f64,
    /// Whether the sky is open to the GNSS antenna now (false in an outage: tunnel, urban
    /// canyon).
    pub gnss_visible: bool,
    /// Extra position error a multipath reflection gives the receiver now, NED, m (zero most of
    /// the time).
    pub multipath_ned_m: [f64; 3],
}
