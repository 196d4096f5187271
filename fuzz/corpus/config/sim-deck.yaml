seed: 7
motion: {type: deck, speed_mps: 1.5, deck: {roll_amplitude_rad: 0.1}}
imu: {rate_hz: 200}
