# LED parts the design optimiser may choose from. Per part: peak wavelength and spectral FWHM (nm),
# on-axis radiant intensity at the highest continuous drive (mW/sr), viewing half angle (deg),
# forward voltage (V) and that drive current (mA). Sources: research/sensors.md section 4
# ([L1] Epitex SMC870 technical data 2011, [L2] TOYO TY-50IR4W20-940-15 datasheet).
# `assumed` lists every field that no stored source gives (ASSUMPTION, a gap to close with a
# vendor datasheet); the optimiser treats them like the sourced ones.
smc870:
  description: Epitex SMC870, ceramic SMD, 870 nm
  peak_nm: 870.0              # [L1] 870 (860-880)
  fwhm_nm: 40.0               # [L1]
  radiant_intensity_mW_sr: 20.0  # [L1] at 100 mA (20 ms pulses); 10 at 50 mA
  half_angle_deg: 55.0        # [L1]
  current_mA: 100.0           # [L1] IF max
  forward_voltage_V: 1.6      # [L1] 1.45 typ / 1.6 max at 50 mA
  assumed: []
smc940:
  description: Epitex SMC940 (paper 2's part), modelled on the SMC870 of the same series
  peak_nm: 940.0              # paper 2 (Chen et al. 2013)
  fwhm_nm: 40.0
  radiant_intensity_mW_sr: 20.0
  half_angle_deg: 55.0
  current_mA: 100.0
  forward_voltage_V: 1.6
  assumed: [fwhm_nm, radiant_intensity_mW_sr, half_angle_deg, current_mA, forward_voltage_V]  # SMC870 template
ty50ir940:
  description: TOYO TY-50IR4W20-940-15, 5 mm through-hole, 940 nm, narrow beam
  peak_nm: 940.0              # [L2]
  fwhm_nm: 50.0
  radiant_intensity_mW_sr: 15.0  # [L2] typ at 20 mA
  half_angle_deg: 10.0        # [L2] 2 theta_1/2 = 20 deg
  current_mA: 20.0            # [L2]
  forward_voltage_V: 1.5      # [L2] 1.2 typ / 1.5 max
  assumed: [fwhm_nm]
swir1050:
  description: generic 1050 nm SMD emitter (SMC-series shape, lower intensity)
  peak_nm: 1050.0
  fwhm_nm: 50.0
  radiant_intensity_mW_sr: 10.0
  half_angle_deg: 55.0
  current_mA: 100.0
  forward_voltage_V: 1.4
  assumed: [peak_nm, fwhm_nm, radiant_intensity_mW_sr, half_angle_deg, current_mA, forward_voltage_V]
swir1300:
  description: generic 1300 nm InGaAsP SMD emitter
  peak_nm: 1300.0
  fwhm_nm: 80.0
  radiant_intensity_mW_sr: 5.0
  half_angle_deg: 55.0
  current_mA: 100.0
  forward_voltage_V: 1.3
  assumed: [peak_nm, fwhm_nm, radiant_intensity_mW_sr, half_angle_deg, current_mA, forward_voltage_V]
swir1550:
  description: generic 1550 nm InGaAsP SMD emitter
  peak_nm: 1550.0
  fwhm_nm: 100.0
  radiant_intensity_mW_sr: 4.0
  half_angle_deg: 55.0
  current_mA: 100.0
  forward_voltage_V: 1.3
  assumed: [peak_nm, fwhm_nm, radiant_intensity_mW_sr, half_angle_deg, current_mA, forward_voltage_V]
