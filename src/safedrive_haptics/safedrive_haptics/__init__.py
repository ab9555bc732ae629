# SPDX-License-Identifier: Apache-2.0
"""Serial haptic actuator driver with watchdog and EBA request."""
