//! Unit conversions at the edges. Everything inside the crate is SI (m, s, kg, N, rad, K, Pa);
//! the factors below are used only where data enters or leaves in other units.
//!
//! May use: nothing else in the crate.

/// Metres per foot (exact).
pub const M_PER_FT: f64 = 0.3048;
/// Kilograms per slug.
pub const KG_PER_SLUG: f64 = 14.593_902_937_206_364;
/// Newtons per pound-force (exact).
pub const N_PER_LBF: f64 = 4.448_221_615_260_5;
/// Pascals per hectopascal.
pub const PA_PER_HPA: f64 = 100.0;
/// Kelvin at 0 degrees Celsius.
pub const KELVIN_AT_0C: f64 = 273.15;
/// Tesla per gauss.
pub const TESLA_PER_GAUSS: f64 = 1e-4;
/// Metres per second per knot (exact).
pub const MPS_PER_KT: f64 = 1852.0 / 3600.0;

// ---------------------------------------------------------------------------------------
// MAVLink edge conversions (src/link): the scaled integers of common.xml. Each function
// rounds to the nearest integer and saturates at the integer type's range; NaN maps to 0
// (Rust's `as` from float to integer saturates and sends NaN to 0, which is relied on
// here). Callers that must report non-finite values (the link counts them) check first.
// ---------------------------------------------------------------------------------------

/// MAVLink `degE7` units per degree (latitude, longitude as i32).
pub const DEGE7_PER_DEG: f64 = 1e7;
/// Millimetres per metre (MAVLink altitudes as i32 mm).
pub const MM_PER_M: f64 = 1000.0;
/// Centimetres per metre (MAVLink speeds in cm/s, GPS eph/epv in cm).
pub const CM_PER_M: f64 = 100.0;
/// Centidegrees per degree (MAVLink headings, course over ground).
pub const CDEG_PER_DEG: f64 = 100.0;
/// Standard gravity, m/s^2 (CGPM 1901; the "g" of MAVLink's milli-g, `mG`).
pub const G0_MPS2: f64 = 9.80665;
/// Gauss per tesla.
pub const GAUSS_PER_TESLA: f64 = 1e4;

/// Degrees to MAVLink degE7 (i32).
pub fn deg_to_dege7(deg: f64) -> i32 {
    (deg * DEGE7_PER_DEG).round() as i32
}

/// Metres to millimetres (i32), e.g. HIL_GPS.alt, GLOBAL_POSITION_INT.relative_alt.
pub fn m_to_mm(m: f64) -> i32 {
    (m * MM_PER_M).round() as i32
}

/// Metres to centimetres (u16), e.g. HIL_GPS.eph/epv (PX4 reads them as cm:
/// docs/px4-hil.md, HIL_GPS). Negative values give 0.
pub fn m_to_cm_u16(m: f64) -> u16 {
    (m * CM_PER_M).round() as u16
}

/// m/s to cm/s (i16), e.g. HIL_GPS.vn/ve/vd, HIL_STATE_QUATERNION.vx/vy/vz.
pub fn mps_to_cmps_i16(v: f64) -> i16 {
    (v * CM_PER_M).round() as i16
}

/// m/s to cm/s (u16), e.g. HIL_GPS.vel, HIL_STATE_QUATERNION.true_airspeed. Negative gives 0.
pub fn mps_to_cmps_u16(v: f64) -> u16 {
    (v * CM_PER_M).round() as u16
}

/// A heading or course in degrees to centidegrees in 0..=35999 (u16), wrapped, e.g.
/// HIL_GPS.cog, GLOBAL_POSITION_INT.hdg. NaN gives 0.
pub fn deg_to_cdeg_heading(deg: f64) -> u16 {
    let c = (deg * CDEG_PER_DEG).round().rem_euclid(36000.0);
    // rem_euclid of a value just below 0 can round to exactly 36000
    if c >= 36000.0 { 0 } else { c as u16 }
}

/// m/s^2 to milli-g (i16), the unit common.xml gives HIL_STATE_QUATERNION.xacc..zacc.
pub fn mps2_to_milli_g(a: f64) -> i16 {
    (a / G0_MPS2 * 1000.0).round() as i16
}

/// m/s^2 to mm/s^2 (i16). PX4's simulator_mavlink reads HIL_STATE_QUATERNION.xacc..zacc
/// as `value / 1000` m/s^2 (not milli-g), and Gazebo-classic sends m/s^2 x 1000; the link
/// sends this so that PX4's ground-truth topics are right (1 mG = 9.80665 mm/s^2).
pub fn mps2_to_mmps2(a: f64) -> i16 {
    (a * 1000.0).round() as i16
}

/// Pascals to hectopascals (HIL_SENSOR.abs_pressure/diff_pressure).
pub fn pa_to_hpa(pa: f64) -> f64 {
    pa / PA_PER_HPA
}

/// Kelvin to degrees Celsius (HIL_SENSOR.temperature).
pub fn kelvin_to_degc(k: f64) -> f64 {
    k - KELVIN_AT_0C
}

/// Tesla to gauss (HIL_SENSOR.xmag..zmag).
pub fn tesla_to_gauss(t: f64) -> f64 {
    t * GAUSS_PER_TESLA
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mavlink_integers_round_and_saturate() {
        // Zurich home of PX4 SITL: 47.397742 deg -> 473977420 degE7 exactly.
        assert_eq!(deg_to_dege7(47.397742), 473_977_420);
        assert_eq!(deg_to_dege7(-8.5455941), -85_455_941);
        assert_eq!(m_to_mm(488.0006), 488_001);
        assert_eq!(m_to_mm(1e12), i32::MAX);
        assert_eq!(m_to_cm_u16(-1.0), 0);
        assert_eq!(m_to_cm_u16(0.3), 30);
        assert_eq!(mps_to_cmps_i16(-1.234), -123);
        assert_eq!(mps_to_cmps_i16(1e6), i16::MAX);
        assert_eq!(mps_to_cmps_u16(12.345), 1235);
        assert_eq!(mps2_to_milli_g(-G0_MPS2), -1000);
        assert_eq!(mps2_to_mmps2(-9.81), -9810);
        assert_eq!(pa_to_hpa(101_325.0), 1013.25);
        assert_eq!(tesla_to_gauss(50e-6), 0.5);
    }

    #[test]
    fn nan_becomes_zero_not_a_panic() {
        assert_eq!(deg_to_dege7(f64::NAN), 0);
        assert_eq!(m_to_mm(f64::NAN), 0);
        assert_eq!(mps_to_cmps_i16(f64::NAN), 0);
        assert_eq!(deg_to_cdeg_heading(f64::NAN), 0);
        assert_eq!(mps2_to_milli_g(f64::INFINITY), i16::MAX);
    }

    #[test]
    fn headings_wrap_into_0_to_35999_cdeg() {
        assert_eq!(deg_to_cdeg_heading(0.0), 0);
        assert_eq!(deg_to_cdeg_heading(359.996), 0); // rounds to 36000 -> wraps
        assert_eq!(deg_to_cdeg_heading(359.99), 35999);
        assert_eq!(deg_to_cdeg_heading(-90.0), 27000);
        assert_eq!(deg_to_cdeg_heading(450.0), 9000);
    }
}
