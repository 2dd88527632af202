# brsbench-import source=cwru src_dir=../shared/data/cwru out_dir=data/cwru_real
# Real recordings as a dataset in the generated schema: the CWRU files by the package's table
# (source=cwru; cwru_sensor=DE, FE, near or BA picks the accelerometer: FE, the fan-end ball
# files 282-293 and 97, with channel=acc_yh2), or anyone's listed in a CSV
# table (source=files table=recordings.csv; relative paths under src_dir, else the table's
# folder). Every key, its default and its range: brsbench.config.ImportConfig (README, "Real
# recordings").
defaults:
  - base_import
  - _self_
  - override hydra/job_logging: none
  - override hydra/hydra_logging: none

hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
