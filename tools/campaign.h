/* SPDX-License-Identifier: GPL-3.0-or-later */
/* campaign.h - internal: hil campaign's readers of outside input, callable
 * alone (the fuzz harness): a campaign file (0, or <0 with the message
 * printed) and a campaign directory's collect (hil_cmd.h's exit status). */
#ifndef HIL_CAMPAIGN_H
#define HIL_CAMPAIGN_H

int hil_campaign_read(const char *file);
int hil_campaign_collect(const char *dir, int quiet);

#endif
