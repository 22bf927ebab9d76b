//! Writing the calibration file: [`ImuCalibration<f64>`] serialised as TOML, and merging one
//! fit into an existing calibration. (Reading and validating a file is
//! `dlkf_io::load_calibration`.)

use dlkf::ImuCalibration;

/// Which section of the file a fit replaces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Section {
    /// `[gyro]`.
    Gyro(dlkf::Calibration<f64>),
    /// `[accel]`.
    Accel(dlkf::Calibration<f64>),
    /// `[mag]` with `field_norm` and `dip` (a `None` dip removes a stale one).
    Mag {
        /// The magnetometer correction.
        calibration: dlkf::Calibration<f64>,
        /// Local field magnitude, corrected units.
        field_norm: f64,
        /// Dip angle, rad.
        dip: Option<f64>,
    },
}

/// Serialises a calibration as TOML (absent sections are omitted).
pub fn to_toml(cal: &ImuCalibration<f64>) -> Result<String, toml::ser::Error> {
    toml::to_string(cal)
}

/// Replaces one sensor's section of `cal`, keeping the others.
pub fn merge(mut cal: ImuCalibration<f64>, section: Section) -> ImuCalibration<f64> {
    match section {
        Section::Gyro(c) => cal.gyro = Some(c),
        Section::Accel(c) => cal.accel = Some(c),
        Section::Mag {
            calibration,
            field_norm,
            dip,
        } => {
            cal.mag = Some(calibration);
            cal.field_norm = Some(field_norm);
            cal.dip = dip;
        }
    }
    cal
}

/// The dip (rad) of the magnetometer alignment in `cal` that merging `section` makes stale:
/// `section` is a new accelerometer calibration and `cal` holds an aligned `[mag]` (a `dip`),
/// whose static poses were corrected by the accelerometer calibration `cal` held then (or by
/// none). `None` for any other merge, or the same accelerometer calibration again.
pub fn stale_mag_alignment(cal: &ImuCalibration<f64>, section: &Section) -> Option<f64> {
    match section {
        Section::Accel(accel) if cal.accel.as_ref() != Some(accel) && cal.mag.is_some() => cal.dip,
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dlkf::Calibration;

    /// Writing then reading gives the same numbers; merging keeps the other sections and
    /// replaces the merged one (a `None` dip removes the old dip).
    #[test]
    fn round_trip_and_merge() {
        let gyro = Calibration::offset_only([0.01, -0.02, 0.003]);
        let cal = merge(ImuCalibration::default(), Section::Gyro(gyro));
        let mag = Calibration {
            matrix: [[1.1, 0.02, 0.0], [0.02, 0.9, 0.01], [0.0, 0.01, 1.0]],
            offset: [12.5, -3.0, 40.0],
        };
        let section = |dip| Section::Mag {
            calibration: mag,
            field_norm: 48.2,
            dip,
        };
        let cal = merge(cal, section(Some(0.7)));
        let back: ImuCalibration<f64> = toml::from_str(&to_toml(&cal).unwrap()).expect("parse");
        assert_eq!(back, cal);
        assert_eq!(back.gyro, Some(gyro));
        assert_eq!(back.accel, None);
        assert_eq!(merge(back, section(None)).dip, None);
    }

    /// A new accelerometer calibration makes an aligned `[mag]` stale; the same one again, an
    /// unaligned `[mag]`, no `[mag]`, or another sensor's section do not.
    #[test]
    fn a_new_accelerometer_makes_the_alignment_stale() {
        let accel = |o| Section::Accel(Calibration::offset_only([o, 0.0, 0.0]));
        let mag = Section::Mag {
            calibration: Calibration::identity(),
            field_norm: 50.0,
            dip: Some(1.0),
        };
        let with_mag = merge(merge(ImuCalibration::default(), accel(0.1)), mag);
        assert_eq!(stale_mag_alignment(&with_mag, &accel(0.2)), Some(1.0));
        assert_eq!(stale_mag_alignment(&with_mag, &accel(0.1)), None);
        let gyro = Section::Gyro(Calibration::offset_only([0.01, 0.0, 0.0]));
        assert_eq!(stale_mag_alignment(&with_mag, &gyro), None);
        let no_accel = ImuCalibration {
            accel: None,
            ..with_mag
        };
        assert_eq!(stale_mag_alignment(&no_accel, &accel(0.1)), Some(1.0));
        let unaligned = ImuCalibration {
            dip: None,
            ..with_mag
        };
        assert_eq!(stale_mag_alignment(&unaligned, &accel(0.2)), None);
        assert_eq!(
            stale_mag_alignment(&ImuCalibration::default(), &accel(0.2)),
            None
        );
    }
}
