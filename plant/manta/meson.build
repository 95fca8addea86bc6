# SPDX-License-Identifier: GPL-3.0-or-later
# plant/manta: appends its sources to plant_src.
