# brsbench-bench split=noise_shift data_dir=data/small
# Train and validate at SNR >= 10 dB (and clean), test at SNR <= 0 dB.
name: noise_shift
fractions: [0.6, 0.2, 0.2]
high_snr_db: 10.0
low_snr_db: 0.0
