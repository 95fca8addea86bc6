/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * can.h - the CAN layer: SocketCAN transport (classic and FD), the DBC frame
 * catalog and its signal codec, and candump-format logs.
 *
 * can/ knows nothing of physics.  It uses libc only.  Functions return 0 or a
 * positive count on success and a negative errno-style code on failure.
 */
#ifndef CAN_H
#define CAN_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

/* ------------------------------------------------------------------ frames */

enum {
	CAN_MSG_EFF = 1u << 0, /* 29-bit extended identifier */
	CAN_MSG_RTR = 1u << 1, /* remote transmission request (classic only) */
	CAN_MSG_ERR = 1u << 2, /* error frame (id holds the CAN_ERR_* class) */
	CAN_MSG_FD = 1u << 3,  /* CAN FD frame */
	CAN_MSG_BRS = 1u << 4, /* FD bit-rate switch */
	CAN_MSG_ESI = 1u << 5, /* FD error-state indicator */
	CAN_MSG_FDF = 1u << 6, /* FD format bit as newer kernels report it (CANFD_FDF) */
};

#define CAN_MSG_MAXLEN 64

/* One frame, classic or FD, with its time stamp. */
typedef struct can_msg {
	int64_t t_ns;     /* receive (kernel) or log time [ns since the epoch or run start] */
	uint32_t id;      /* 11- or 29-bit identifier, without flag bits */
	uint8_t flags;    /* CAN_MSG_* */
	uint8_t len;      /* payload length [bytes]: 0..8 classic, FD lengths up to 64 */
	uint8_t data[CAN_MSG_MAXLEN];
} can_msg;

/* Is len a valid payload length for a classic (fd=0) or FD (fd=1) frame? */
int can_len_valid(unsigned len, int fd);

/* ------------------------------------------------------------- diagnostics */

/* Where and why input was rejected: "file:line:col: message". */
typedef struct can_diag {
	char file[256];
	int line;
	int col;
	char msg[256];
} can_diag;

/* Print d as "file:line:col: error: msg" on f. */
void can_diag_print(const can_diag *d, FILE *f);

/* --------------------------------------------------------------------- DBC */

typedef enum can_valtype {
	CAN_VAL_INT = 0,
	CAN_VAL_FLOAT32 = 1,
	CAN_VAL_FLOAT64 = 2,
} can_valtype;

typedef enum can_mux_role {
	CAN_MUX_NONE = 0,  /* always present */
	CAN_MUX_SWITCH,    /* the multiplexor ("M") */
	CAN_MUX_MUXED,     /* present when the multiplexor equals mux_val ("mN") */
} can_mux_role;

typedef struct can_valdesc {
	int64_t value;
	char *desc;
} can_valdesc;

typedef struct can_sigdef {
	char *name;
	unsigned start;     /* DBC start bit (LSB for Intel, MSB for Motorola) */
	unsigned len;       /* [bits], 1..64 */
	int big_endian;     /* 1 for Motorola (@0), 0 for Intel (@1) */
	int is_signed;
	can_valtype valtype;
	double factor, offset;
	double min, max;    /* physical range; min == max == 0 means none given */
	char *unit;
	char *receivers;    /* comma-separated node names */
	char *comment;      /* CM_ SG_, or NULL */
	can_mux_role mux;
	unsigned mux_val;
	size_t n_vals;
	can_valdesc *vals;  /* VAL_ table */
	unsigned line;      /* where it was declared */
} can_sigdef;

typedef struct can_msgdef {
	uint32_t id;        /* without the extended flag */
	int ext;            /* 29-bit */
	char *name;
	unsigned dlc;       /* payload length [bytes], 0..64 */
	char *transmitter;
	char *comment;
	int cycle_ms;       /* GenMsgCycleTime, or 0 when not cyclic */
	size_t n_sigs;
	can_sigdef *sigs;
	int mux_index;      /* index of the multiplexor in sigs, or -1 */
	unsigned line;
} can_msgdef;

typedef struct can_dbc can_dbc;

/* The most signals a message may have (a catalog with more is refused): a
 * CAN FD frame of 64 bytes holds 512 one-bit signals.  Decoders size their
 * value buffers by it, so no frame can write past them. */
#define CAN_MAX_SIGS 512
/* The largest catalog file read (the robots' are a few kB; 80,000 messages
 * are 6 MB). */
#define CAN_DBC_MAX_BYTES (64 << 20)

/* Parse a DBC file.  On failure *d says where and what was expected. */
int can_dbc_load(const char *path, can_dbc **out, can_diag *d);
/* Parse DBC text of length n; name is used in diagnostics. */
int can_dbc_parse(const char *text, size_t n, const char *name, can_dbc **out, can_diag *d);
void can_dbc_free(can_dbc *dbc);

size_t can_dbc_n_msgs(const can_dbc *dbc);
const can_msgdef *can_dbc_msg(const can_dbc *dbc, size_t i);
const can_msgdef *can_dbc_find_id(const can_dbc *dbc, uint32_t id, int ext);
const can_msgdef *can_dbc_find_name(const can_dbc *dbc, const char *name);
/* Index of a signal by name in m, or -1. */
int can_msgdef_sig_index(const can_msgdef *m, const char *name);
/* A hash of the catalog's text (FNV-1a 64), for run manifests. */
uint64_t can_dbc_hash(const can_dbc *dbc);
/* The description of value v in s's VAL_ table, or NULL. */
const char *can_sig_value_desc(const can_sigdef *s, int64_t v);

/* ------------------------------------------------------------------- codec */

/* What encoding does with a physical value outside [min, max] or outside
 * what the raw field can hold.  NaN and infinities are always rejected. */
typedef enum can_range_policy {
	CAN_RANGE_REJECT = 0, /* return -ERANGE and leave the frame unbuilt */
	CAN_RANGE_CLAMP,      /* clamp to the nearest limit and count it */
} can_range_policy;

/* Is signal s present in a frame whose multiplexor value is muxval? */
int can_sig_active(const can_msgdef *m, const can_sigdef *s, uint64_t muxval);

/* Raw field of s from data (len bytes).  -EINVAL if it lies past len. */
int can_sig_get_raw(const can_sigdef *s, const uint8_t *data, size_t len, uint64_t *raw);
void can_sig_put_raw(const can_sigdef *s, uint8_t *data, uint64_t raw);
/* Raw field to physical value (sign, float types, factor, offset). */
double can_sig_raw_to_phys(const can_sigdef *s, uint64_t raw);
/* Physical to raw.  Returns 0, 1 when the value was clamped (CLAMP policy),
 * -ERANGE when out of range (REJECT), -EDOM for NaN/infinite input. */
int can_sig_phys_to_raw(const can_sigdef *s, double phys, can_range_policy pol, uint64_t *raw);
/* Is phys inside the signal's declared [min, max] (always when none given)? */
int can_sig_in_range(const can_sigdef *s, double phys);

/* Decode a frame of message m into phys[] (m->n_sigs entries).  active[i] is
 * set to 1 for signals present under the frame's multiplexor value, else 0
 * (phys[i] = NaN).  Returns the number of decoded signals that lie outside
 * their declared range, or -EINVAL when the frame is shorter than m's DLC. */
int can_msg_decode(const can_msgdef *m, const can_msg *f, double *phys, uint8_t *active);

/* Encode phys[] into frame f (id, flags, len = m->dlc, data).  Signals not
 * active under the multiplexor value in phys[mux_index] are ignored.
 * Returns the number of clamped signals (>= 0), or -ERANGE / -EDOM naming the
 * offending signal's index in *bad_sig (when bad_sig is not NULL). */
int can_msg_encode(const can_msgdef *m, const double *phys, can_range_policy pol,
		   can_msg *f, int *bad_sig);

/* ------------------------------------------------------------ candump logs */

/* One log line "(sec.usec) iface ID#DATA" (candump -L, canplayer -I), no
 * newline.  Returns the length or -ENOSPC. */
int can_log_format(const can_msg *f, const char *iface, char *buf, size_t n);
/* Parse one log line.  Lines without a time stamp "(..)" get t_ns = -1 and
 * lines without an interface get iface "".  On failure d->col says where. */
int can_log_parse(const char *line, can_msg *f, char *iface, size_t iface_n, can_diag *d);
/* Parse just "ID#DATA" (cansend's notation). */
int can_frame_parse(const char *s, can_msg *f, can_diag *d);
/* Write "ID#DATA" of f into buf. */
int can_frame_format(const can_msg *f, char *buf, size_t n);

/* ----------------------------------------------------------- SocketCAN I/O */

typedef enum can_tx_policy {
	CAN_TX_DROP = 0, /* ENOBUFS: drop the frame and count it */
	CAN_TX_QUEUE,    /* ENOBUFS: keep it in a bounded backlog sent first on the
			    next call; a full backlog drops its oldest and counts it */
} can_tx_policy;

typedef enum can_bus_state {
	CAN_STATE_ACTIVE = 0,
	CAN_STATE_WARNING,
	CAN_STATE_PASSIVE,
	CAN_STATE_BUS_OFF,
} can_bus_state;

typedef struct can_sock_stats {
	uint64_t rx_frames, tx_frames;
	uint64_t rx_errors;        /* error frames received */
	uint64_t rx_dropped;       /* kernel socket-queue overflows (SO_RXQ_OVFL) */
	uint64_t rx_bad_size;      /* reads that were not a CAN or CAN FD frame (-EPROTO) */
	uint64_t tx_enobufs;       /* sends that met ENOBUFS */
	uint64_t tx_dropped;       /* frames dropped by the TX policy */
	uint64_t tx_queued;        /* frames put in the backlog */
	uint64_t link_down;        /* times the interface was seen going down */
	uint64_t link_up;          /* times it came back */
	uint64_t reopen;           /* times the socket was re-created */
} can_sock_stats;

#define CAN_TX_BACKLOG 256
#define CAN_MAX_FILTERS 64
/* Frames taken from the kernel in one recvmmsg (can_sock_recv hands them
 * out one at a time) and sent in one sendmmsg (can_sock_send_many): under
 * user-mode-linux every system call is a trap that costs tens of
 * microseconds, so a tick's frames share one. */
#define CAN_RX_BATCH 16
#define CAN_TX_BATCH 32

typedef struct can_idfilter {
	uint32_t id, mask; /* match when (rx_id & mask) == (id & mask) */
	int ext;           /* 1: 29-bit ids, 0: 11-bit ids */
} can_idfilter;

typedef struct can_sock_opts {
	int fd_frames;         /* accept and send CAN FD frames */
	int recv_own;          /* receive our own transmitted frames */
	int errors;            /* subscribe to error frames */
	can_tx_policy tx_policy;
	size_t n_filters;      /* 0: receive everything */
	can_idfilter filters[CAN_MAX_FILTERS];
	int rcvbuf;            /* SO_RCVBUF [bytes], 0 for the default */
} can_sock_opts;

typedef struct can_sock {
	int fd;
	int ifindex;
	char ifname[16];
	can_sock_opts opts;
	int link_up;
	can_bus_state state;
	uint32_t last_rxq_ovfl;
	can_sock_stats st;
	size_t q_head, q_len;
	can_msg q[CAN_TX_BACKLOG];
	/* received, not yet handed out (kernel form; converted by can_sock_recv) */
	size_t rx_i, rx_n;
	struct can_rx_slot {
		_Alignas(8) unsigned char frame[72];  /* struct canfd_frame */
		_Alignas(8) unsigned char ctrl[64];   /* its control messages */
		size_t len, ctrl_len;
	} rx[CAN_RX_BATCH];
} can_sock;

/* Default options: classic frames, errors subscribed, DROP policy. */
void can_sock_opts_default(can_sock_opts *o);
/* Open a non-blocking raw socket bound to ifname. */
int can_sock_open(can_sock *s, const char *ifname, const can_sock_opts *o);
void can_sock_close(can_sock *s);

/* Receive one frame into f.  Returns 1 with a frame, 0 when none is waiting
 * (-EAGAIN is not an error), or a negative code (-ENETDOWN when the link
 * went down, -EPROTO for a read that was not a CAN frame, counted in
 * rx_bad_size, after which the next may be one; -ENOTCONN for the end of a
 * socket-pair bus).  Error frames are returned with CAN_MSG_ERR set and also
 * update s->state. */
int can_sock_recv(can_sock *s, can_msg *f);
/* Send f.  Returns 1 sent, 0 queued (QUEUE policy), or negative: -ENOBUFS
 * dropped (DROP policy), -ENETDOWN, -EINVAL (bad length for the mode). */
int can_sock_send(can_sock *s, const can_msg *f);
/* Send f[0..n-1] in order, in one system call where the path takes them
 * all; rc[i] is what can_sock_send would have returned for f[i] (a frame
 * the path refuses and those after it go one by one, so the policy and the
 * counts are the same).  Returns the number sent or queued. */
size_t can_sock_send_many(can_sock *s, const can_msg *f, size_t n, int *rc);
/* Try to send the backlog; returns the number left in it. */
int can_sock_flush(can_sock *s);
/* Check the link: notes down/up transitions, re-creates the socket when the
 * interface was removed and reappeared.  Returns 1 up, 0 down, <0 error. */
int can_sock_check_link(can_sock *s);
/* Poll for readability up to timeout_ms (-1: forever).  1 ready (a frame
 * already taken from the kernel counts), 0 timeout. */
int can_sock_wait(const can_sock *s, int timeout_ms);
/* As can_sock_wait, but first polls without sleeping for up to spin_ns
 * (0: not at all): a reply that comes within it is taken without the
 * scheduler's sleep and wake-up, at the price of a busy CPU meanwhile
 * (lockstep with each side on a core of its own). */
int can_sock_wait_spin(const can_sock *s, int timeout_ms, long spin_ns);

const char *can_bus_state_name(can_bus_state st);
/* A short description of error frame f ("bus-off", "controller: rx-passive"). */
void can_err_describe(const can_msg *f, char *buf, size_t n);

#endif
