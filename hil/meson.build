# SPDX-License-Identifier: GPL-3.0-or-later
# hil/: the bridge (loop, binding, faults, recording, DDS publisher).
