# SPDX-License-Identifier: GPL-3.0-or-later
# controllers/: reference controller nodes, each its own process on a CAN bus.
