/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * socket.c - SocketCAN raw sockets: classic and FD frames, non-blocking,
 * kernel receive time stamps, id filters, error frames turned into a bus
 * state, an explicit policy for a full transmit path, and the link watched
 * so that an interface that goes down (or is re-created) is recovered.
 *
 * Nothing is lost silently: every frame the kernel or this module drops is
 * counted in can_sock_stats.
 */
#include "can.h"

#include <errno.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdint.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

void can_sock_opts_default(can_sock_opts *o)
{
	memset(o, 0, sizeof *o);
	o->errors = 1;
	o->tx_policy = CAN_TX_DROP;
}

static int set_opt(int fd, int level, int name, const void *v, socklen_t n)
{
	return setsockopt(fd, level, name, v, n) < 0 ? -errno : 0;
}

static int apply_filters(int fd, const can_sock_opts *o)
{
	struct can_filter flt[CAN_MAX_FILTERS];
	if (o->n_filters == 0)
		return 0;
	for (size_t i = 0; i < o->n_filters && i < CAN_MAX_FILTERS; i++) {
		const can_idfilter *f = &o->filters[i];
		flt[i].can_id = f->ext ? (f->id & CAN_EFF_MASK) | CAN_EFF_FLAG : f->id & CAN_SFF_MASK;
		flt[i].can_mask = (f->ext ? f->mask & CAN_EFF_MASK : f->mask & CAN_SFF_MASK) | CAN_EFF_FLAG;
	}
	size_t n = o->n_filters < CAN_MAX_FILTERS ? o->n_filters : CAN_MAX_FILTERS;
	return set_opt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, flt, (socklen_t)(n * sizeof flt[0]));
}

/* Socket options of o on fd, in the order the kernel wants them. */
static int configure(int fd, const can_sock_opts *o)
{
	int one = 1;
	int rc = 0;
	can_err_mask_t em = o->errors ? CAN_ERR_MASK : 0;
	if (o->fd_frames)
		rc = set_opt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &one, sizeof one);
	if (!rc && o->recv_own)
		rc = set_opt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &one, sizeof one);
	if (!rc)
		rc = set_opt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof em);
	if (!rc)
		rc = apply_filters(fd, o);
	if (!rc)
		rc = set_opt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
	if (!rc)
		rc = set_opt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one);
	/* past rmem_max only with CAP_NET_ADMIN: try the forced size first */
	if (!rc && o->rcvbuf > 0 &&
	    set_opt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &o->rcvbuf, sizeof o->rcvbuf) < 0)
		rc = set_opt(fd, SOL_SOCKET, SO_RCVBUF, &o->rcvbuf, sizeof o->rcvbuf);
	return rc;
}

static int if_flags(const can_sock *s, short *flags)
{
	struct ifreq ifr;
	memset(&ifr, 0, sizeof ifr);
	memcpy(ifr.ifr_name, s->ifname, sizeof s->ifname);
	if (ioctl(s->fd, SIOCGIFFLAGS, &ifr) < 0)
		return -errno;
	*flags = ifr.ifr_flags;
	return 0;
}

/* Create and bind the socket for s->ifname; s->fd is -1 on failure. */
static int open_bound(can_sock *s)
{
	struct sockaddr_can addr;
	int rc;
	int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
	if (fd < 0)
		return -errno;
	unsigned idx = if_nametoindex(s->ifname);
	if (idx == 0) {
		rc = -ENODEV;
		goto fail;
	}
	rc = configure(fd, &s->opts);
	if (rc)
		goto fail;
	memset(&addr, 0, sizeof addr);
	addr.can_family = AF_CAN;
	addr.can_ifindex = (int)idx;
	if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
		rc = -errno;
		goto fail;
	}
	s->fd = fd;
	s->ifindex = (int)idx;
	s->last_rxq_ovfl = 0;
	short fl = 0;
	s->link_up = if_flags(s, &fl) == 0 && (fl & IFF_UP);
	return 0;
fail:
	close(fd);
	s->fd = -1;
	return rc;
}

int can_sock_open(can_sock *s, const char *ifname, const can_sock_opts *o)
{
	memset(s, 0, sizeof *s);
	s->fd = -1;
	if (!ifname || strlen(ifname) >= sizeof s->ifname)
		return -EINVAL;
	memcpy(s->ifname, ifname, strlen(ifname) + 1);
	if (o)
		s->opts = *o;
	else
		can_sock_opts_default(&s->opts);
	if (s->opts.n_filters > CAN_MAX_FILTERS)
		return -EINVAL;
	return open_bound(s);
}

void can_sock_close(can_sock *s)
{
	if (s->fd >= 0)
		close(s->fd);
	s->fd = -1;
}

/* Bus state from an error frame (linux/can/error.h). */
static void note_error(can_sock *s, const can_msg *f)
{
	s->st.rx_errors++;
	if (f->id & CAN_ERR_BUSOFF) {
		s->state = CAN_STATE_BUS_OFF;
		return;
	}
	if (f->id & CAN_ERR_RESTARTED)
		s->state = CAN_STATE_ACTIVE;
	if ((f->id & CAN_ERR_CRTL) && f->len >= 2) {
		uint8_t c = f->data[1];
		if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE))
			s->state = CAN_STATE_PASSIVE;
		else if (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING))
			s->state = CAN_STATE_WARNING;
#ifdef CAN_ERR_CRTL_ACTIVE
		else if (c & CAN_ERR_CRTL_ACTIVE)
			s->state = CAN_STATE_ACTIVE;
#endif
	}
}

static void from_kernel(const struct canfd_frame *k, int fd_mtu, can_msg *f)
{
	memset(f, 0, sizeof *f);
	if (k->can_id & CAN_ERR_FLAG) {
		f->flags |= CAN_MSG_ERR;
		f->id = k->can_id & CAN_ERR_MASK;
	} else if (k->can_id & CAN_EFF_FLAG) {
		f->flags |= CAN_MSG_EFF;
		f->id = k->can_id & CAN_EFF_MASK;
	} else {
		f->id = k->can_id & CAN_SFF_MASK;
	}
	if (k->can_id & CAN_RTR_FLAG)
		f->flags |= CAN_MSG_RTR;
	if (fd_mtu) {
		f->flags |= CAN_MSG_FD;
		if (k->flags & CANFD_BRS)
			f->flags |= CAN_MSG_BRS;
		if (k->flags & CANFD_ESI)
			f->flags |= CAN_MSG_ESI;
		if (k->flags & 0x04) /* CANFD_FDF, set by kernels since 6.x */
			f->flags |= CAN_MSG_FDF;
	}
	f->len = k->len > CAN_MSG_MAXLEN ? CAN_MSG_MAXLEN : k->len;
	if (!(f->flags & CAN_MSG_RTR))
		memcpy(f->data, k->data, f->len);
}

/* Time stamp and queue-overflow count from the control messages. */
static void read_cmsgs(can_sock *s, struct msghdr *mh, can_msg *f)
{
	for (struct cmsghdr *c = CMSG_FIRSTHDR(mh); c; c = CMSG_NXTHDR(mh, c)) {
		if (c->cmsg_level != SOL_SOCKET)
			continue;
		if (c->cmsg_type == SO_TIMESTAMPNS) {
			struct timespec ts;
			memcpy(&ts, CMSG_DATA(c), sizeof ts);
			f->t_ns = (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
		} else if (c->cmsg_type == SO_RXQ_OVFL) {
			uint32_t ov;
			memcpy(&ov, CMSG_DATA(c), sizeof ov);
			s->st.rx_dropped += (uint32_t)(ov - s->last_rxq_ovfl);
			s->last_rxq_ovfl = ov;
		}
	}
}

_Static_assert(sizeof(((can_sock *)0)->rx[0].frame) >= sizeof(struct canfd_frame), "rx slot");
_Static_assert(sizeof(((can_sock *)0)->rx[0].ctrl) >=
	       CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(uint32_t)), "rx control");

/* Take what the kernel has, up to CAN_RX_BATCH frames, in one call. */
static int fill(can_sock *s)
{
	struct mmsghdr mm[CAN_RX_BATCH];
	struct iovec iov[CAN_RX_BATCH];
	memset(mm, 0, sizeof mm);
	for (size_t i = 0; i < CAN_RX_BATCH; i++) {
		iov[i] = (struct iovec){.iov_base = s->rx[i].frame, .iov_len = sizeof(struct canfd_frame)};
		mm[i].msg_hdr = (struct msghdr){.msg_iov = &iov[i], .msg_iovlen = 1,
						.msg_control = s->rx[i].ctrl,
						.msg_controllen = sizeof s->rx[i].ctrl};
	}
	int n = recvmmsg(s->fd, mm, CAN_RX_BATCH, MSG_DONTWAIT, NULL);
	if (n < 0)
		return -errno;
	for (int i = 0; i < n; i++) {
		s->rx[i].len = mm[i].msg_len;
		s->rx[i].ctrl_len = mm[i].msg_hdr.msg_controllen;
	}
	s->rx_i = 0;
	s->rx_n = (size_t)n;
	return n;
}

int can_sock_recv(can_sock *s, can_msg *f)
{
	if (s->rx_i >= s->rx_n) {
		if (s->fd < 0)
			return -ENETDOWN;
		int n = fill(s);
		if (n < 0) {
			if (n == -EAGAIN || n == -EWOULDBLOCK || n == -EINTR)
				return 0;
			if (n == -ENETDOWN || n == -ENODEV) {
				if (s->link_up)
					s->st.link_down++;
				s->link_up = 0;
			}
			return n;
		}
		if (n == 0)
			return 0;
		if (!s->link_up) {   /* a frame came: the link is back */
			s->link_up = 1;
			s->st.link_up++;
			s->state = CAN_STATE_ACTIVE;
		}
	}
	struct can_rx_slot *r = &s->rx[s->rx_i++];
	if (r->len == 0)
		return -ENOTCONN; /* a socket-pair bus whose far end is gone */
	if (r->len != CAN_MTU && r->len != CANFD_MTU) {
		s->st.rx_bad_size++; /* not a CAN frame: counted, and the caller reads on */
		return -EPROTO;
	}
	struct canfd_frame k;
	memcpy(&k, r->frame, sizeof k);
	from_kernel(&k, r->len == CANFD_MTU, f);
	f->t_ns = -1;
	struct msghdr mh = {.msg_control = r->ctrl, .msg_controllen = r->ctrl_len};
	read_cmsgs(s, &mh, f);
	if (f->flags & CAN_MSG_ERR)
		note_error(s, f);
	else
		s->st.rx_frames++;
	return 1;
}

static int to_kernel(const can_sock *s, const can_msg *f, struct canfd_frame *k, size_t *mtu)
{
	int fd = (f->flags & CAN_MSG_FD) != 0;
	if (fd && !s->opts.fd_frames)
		return -EINVAL;
	if (!can_len_valid(f->len, fd) || (fd && (f->flags & CAN_MSG_RTR)))
		return -EINVAL;
	memset(k, 0, sizeof *k);
	k->can_id = (f->flags & CAN_MSG_EFF) ? (f->id & CAN_EFF_MASK) | CAN_EFF_FLAG
					     : f->id & CAN_SFF_MASK;
	if (f->flags & CAN_MSG_ERR)
		k->can_id = (f->id & CAN_ERR_MASK) | CAN_ERR_FLAG;
	if (f->flags & CAN_MSG_RTR)
		k->can_id |= CAN_RTR_FLAG;
	k->len = f->len;
	if (fd)
		k->flags = (uint8_t)(((f->flags & CAN_MSG_BRS) ? CANFD_BRS : 0) |
				     ((f->flags & CAN_MSG_ESI) ? CANFD_ESI : 0) |
				     ((f->flags & CAN_MSG_FDF) ? 0x04 : 0));
	memcpy(k->data, f->data, f->len);
	*mtu = fd ? CANFD_MTU : CAN_MTU;
	return 0;
}

/* One write: 1 sent, 0 the path is full (ENOBUFS/EAGAIN), <0 error. */
static int write_one(can_sock *s, const can_msg *f)
{
	struct canfd_frame k;
	size_t mtu;
	int rc = to_kernel(s, f, &k, &mtu);
	if (rc)
		return rc;
	if (s->fd < 0)
		return -ENETDOWN;
	ssize_t n = write(s->fd, &k, mtu);
	if (n == (ssize_t)mtu) {
		s->st.tx_frames++;
		if (!s->link_up) {   /* the kernel took a frame: the link is back */
			s->link_up = 1;
			s->st.link_up++;
			s->state = CAN_STATE_ACTIVE;
		}
		return 1;
	}
	if (n >= 0)
		return -EIO;
	if (errno == ENOBUFS || errno == EAGAIN || errno == EWOULDBLOCK) {
		s->st.tx_enobufs++;
		return 0;
	}
	if (errno == ENETDOWN || errno == ENODEV) {
		if (s->link_up)
			s->st.link_down++;
		s->link_up = 0;
	}
	return -errno;
}

static void backlog_push(can_sock *s, const can_msg *f)
{
	if (s->q_len == CAN_TX_BACKLOG) {
		s->q_head = (s->q_head + 1) % CAN_TX_BACKLOG; /* drop the oldest */
		s->q_len--;
		s->st.tx_dropped++;
	}
	s->q[(s->q_head + s->q_len) % CAN_TX_BACKLOG] = *f;
	s->q_len++;
	s->st.tx_queued++;
}

int can_sock_flush(can_sock *s)
{
	while (s->q_len) {
		int rc = write_one(s, &s->q[s->q_head]);
		if (rc == 0)
			break;
		if (rc < 0 && rc != -EINVAL)
			break; /* link down: keep the backlog for when it returns */
		if (rc < 0)
			s->st.tx_dropped++;
		s->q_head = (s->q_head + 1) % CAN_TX_BACKLOG;
		s->q_len--;
	}
	return (int)s->q_len;
}

int can_sock_send(can_sock *s, const can_msg *f)
{
	struct canfd_frame k;
	size_t mtu;
	int bad = to_kernel(s, f, &k, &mtu);
	if (bad)
		return bad; /* refused as it stands, backlog or not */
	if (s->opts.tx_policy == CAN_TX_QUEUE && s->q_len && can_sock_flush(s) > 0) {
		backlog_push(s, f); /* keep the order: behind what waits already */
		return 0;
	}
	int rc = write_one(s, f);
	if (rc != 0)
		return rc;
	if (s->opts.tx_policy == CAN_TX_QUEUE) {
		backlog_push(s, f);
		return 0;
	}
	s->st.tx_dropped++;
	return -ENOBUFS;
}

size_t can_sock_send_many(can_sock *s, const can_msg *f, size_t n, int *rc)
{
	size_t done = 0, i = 0;
	/* behind a backlog, or on a bus that is down: one by one, as ever */
	if (s->fd < 0 || (s->opts.tx_policy == CAN_TX_QUEUE && s->q_len && can_sock_flush(s) > 0))
		goto one_by_one;
	while (i < n) {
		struct canfd_frame k[CAN_TX_BATCH];
		struct iovec iov[CAN_TX_BATCH];
		struct mmsghdr mm[CAN_TX_BATCH];
		size_t m = 0, first = i;
		/* a run of frames the socket can take (an invalid one ends it) */
		while (i < n && m < CAN_TX_BATCH) {
			size_t mtu;
			if (to_kernel(s, &f[i], &k[m], &mtu))
				break;
			iov[m] = (struct iovec){.iov_base = &k[m], .iov_len = mtu};
			memset(&mm[m], 0, sizeof mm[m]);
			mm[m].msg_hdr.msg_iov = &iov[m];
			mm[m].msg_hdr.msg_iovlen = 1;
			m++, i++;
		}
		if (m == 0) { /* f[i] is refused as it stands: the single path says why */
			rc[i] = can_sock_send(s, &f[i]);
			done += rc[i] >= 0;
			i++;
			continue;
		}
		int sent = sendmmsg(s->fd, mm, (unsigned)m, MSG_DONTWAIT);
		size_t ok = sent > 0 ? (size_t)sent : 0;
		for (size_t j = 0; j < ok; j++) {
			if (mm[j].msg_len != iov[j].iov_len) { /* short: as write_one */
				rc[first + j] = -EIO;
				continue;
			}
			rc[first + j] = 1;
			s->st.tx_frames++;
			done++;
		}
		if (ok < m) { /* the path refused one: it and the rest one by one */
			i = first + ok;
			goto one_by_one;
		}
	}
	return done;
one_by_one:
	for (; i < n; i++) {
		rc[i] = can_sock_send(s, &f[i]);
		done += rc[i] >= 0;
	}
	return done;
}

int can_sock_check_link(can_sock *s)
{
	short fl = 0;
	unsigned idx = if_nametoindex(s->ifname);
	if (idx != 0 && s->fd >= 0 && (int)idx != s->ifindex) {
		can_sock_close(s); /* the interface was removed and re-created */
	}
	if (s->fd < 0) {
		if (idx == 0 || open_bound(s) < 0) {
			if (s->link_up)
				s->st.link_down++;
			s->link_up = 0;
			return 0;
		}
		s->st.reopen++;
		if (s->link_up)
			s->st.link_up++;
		return s->link_up;
	}
	int was = s->link_up;
	int rc = if_flags(s, &fl);
	int up = rc == 0 && (fl & IFF_UP) && idx != 0;
	if (was && !up)
		s->st.link_down++;
	if (!was && up) {
		s->st.link_up++;
		s->state = CAN_STATE_ACTIVE;
	}
	s->link_up = up;
	return up;
}

int can_sock_wait(const can_sock *s, int timeout_ms)
{
	if (s->rx_i < s->rx_n)
		return 1; /* taken from the kernel already */
	struct pollfd p = {.fd = s->fd, .events = POLLIN};
	int rc = poll(&p, 1, timeout_ms);
	if (rc < 0)
		return errno == EINTR ? 0 : -errno;
	return rc > 0;
}

static int64_t mono_ns(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

int can_sock_wait_spin(const can_sock *s, int timeout_ms, long spin_ns)
{
	if (s->rx_i < s->rx_n)
		return 1;
	if (timeout_ms >= 0 && spin_ns > (int64_t)timeout_ms * 1000000)
		spin_ns = (long)((int64_t)timeout_ms * 1000000);   /* never past the wait's own end */
	if (spin_ns > 0) {
		struct pollfd p = {.fd = s->fd, .events = POLLIN};
		int64_t t0 = mono_ns(), t;
		do {
			int rc = poll(&p, 1, 0);
			if (rc)
				return rc > 0 ? 1 : errno == EINTR ? 0 : -errno;
#if defined(__x86_64__) || defined(__i386__)
			__builtin_ia32_pause();
#endif
			t = mono_ns();
		} while (t - t0 < spin_ns);
		if (timeout_ms >= 0) {   /* what the spin took off the wait */
			int64_t left = timeout_ms - (t - t0) / 1000000;
			timeout_ms = left > 0 ? (int)left : 0;
		}
	}
	return can_sock_wait(s, timeout_ms);
}

const char *can_bus_state_name(can_bus_state st)
{
	switch (st) {
	case CAN_STATE_ACTIVE:
		return "error-active";
	case CAN_STATE_WARNING:
		return "error-warning";
	case CAN_STATE_PASSIVE:
		return "error-passive";
	case CAN_STATE_BUS_OFF:
		return "bus-off";
	}
	return "unknown";
}

void can_err_describe(const can_msg *f, char *buf, size_t n)
{
	static const struct {
		uint32_t bit;
		const char *name;
	} cls[] = {
		{CAN_ERR_TX_TIMEOUT, "tx-timeout"}, {CAN_ERR_LOSTARB, "lost-arbitration"},
		{CAN_ERR_CRTL, "controller"}, {CAN_ERR_PROT, "protocol"},
		{CAN_ERR_TRX, "transceiver"}, {CAN_ERR_ACK, "no-ack"},
		{CAN_ERR_BUSOFF, "bus-off"}, {CAN_ERR_BUSERROR, "bus-error"},
		{CAN_ERR_RESTARTED, "restarted"},
	};
	size_t k = 0;
	buf[0] = 0;
	for (size_t i = 0; i < sizeof cls / sizeof cls[0] && k < n; i++) {
		if (!(f->id & cls[i].bit))
			continue;
		int w = snprintf(buf + k, n - k, "%s%s", k ? "," : "", cls[i].name);
		if (w > 0)
			k += (size_t)w;
	}
	if ((f->id & CAN_ERR_CRTL) && f->len >= 2 && k < n) {
		uint8_t c = f->data[1];
		snprintf(buf + k, n - k, "%s%s", k ? ":" : "",
			 (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) ? "error-passive" :
			 (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) ? "error-warning" :
			 (c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) ? "overflow" : "other");
	}
	if (!buf[0])
		snprintf(buf, n, "unspecified");
}
