# SPDX-License-Identifier: GPL-3.0-or-later
# plant/manta: appends its sources to plant_src.
plant_src += files(
  'manta_linkage.c',
  'manta_fin.c',
  'manta_body.c',
  'manta_params.c',
  'manta_ext.c',
  'manta_step.c',
  'manta_exp.c',
  'manta_fit.c',
)
