/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_txpolicy.c - a full transmit path is handled by an explicit policy
 * and nothing is lost silently.  The socket's descriptor is swapped for one
 * end of a non-blocking datagram socket pair with a small buffer, which
 * fills just as a CAN interface's queue does (EAGAIN/ENOBUFS); the other
 * end plays the bus and must see every frame that was not counted dropped,
 * in order.  The batched calls (can_sock_send_many, can_sock_recv's
 * recvmmsg) keep the same accounting and order.
 */
#include "can.h"

#include <errno.h>
#include <linux/can.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "../check.h"

static void fake_sock(can_sock *s, int fd[2], can_tx_policy pol)
{
	memset(s, 0, sizeof *s);
	socketpair(AF_UNIX, SOCK_DGRAM | SOCK_NONBLOCK, 0, fd);
	int small = 4096;
	setsockopt(fd[0], SOL_SOCKET, SO_SNDBUF, &small, sizeof small);
	setsockopt(fd[1], SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
	s->fd = fd[0];
	s->link_up = 1;
	snprintf(s->ifname, sizeof s->ifname, "fake0");
	can_sock_opts_default(&s->opts);
	s->opts.tx_policy = pol;
}

static can_msg numbered(uint32_t i)
{
	can_msg f = {.id = 0x100, .len = 8};
	memcpy(f.data, &i, sizeof i);
	return f;
}

/* Read what reached the bus; check it is in order; return the count. */
static int drain(int fd, uint32_t *last, int *in_order)
{
	struct can_frame k;
	int n = 0;
	while (read(fd, &k, sizeof k) == (ssize_t)sizeof k) {
		uint32_t v;
		memcpy(&v, k.data, sizeof v);
		if (*last != UINT32_MAX && v <= *last)
			*in_order = 0;
		*last = v;
		n++;
	}
	return n;
}

static void test_drop(void)
{
	can_sock s;
	int fd[2];
	fake_sock(&s, fd, CAN_TX_DROP);
	int sent = 0, refused = 0;
	for (uint32_t i = 0; i < 2000; i++) {
		can_msg f = numbered(i);
		int rc = can_sock_send(&s, &f);
		sent += rc == 1;
		refused += rc == -ENOBUFS;
	}
	uint32_t last = UINT32_MAX;
	int in_order = 1;
	int got = drain(fd[1], &last, &in_order);
	CHECK(refused > 0, "the path never filled (test is void)");
	CHECK(sent + refused == 2000, "sent %d + refused %d != 2000", sent, refused);
	CHECK((int)s.st.tx_dropped == refused && (int)s.st.tx_enobufs == refused,
	      "dropped %llu, full %llu, refused %d", (unsigned long long)s.st.tx_dropped,
	      (unsigned long long)s.st.tx_enobufs, refused);
	CHECK(got == sent && in_order, "bus saw %d of %d sent", got, sent);
	printf("ok   DROP: %d sent, %d refused with -ENOBUFS and counted, bus saw %d\n", sent, refused, got);
	close(fd[0]);
	close(fd[1]);
}

/* Let the bus take everything: drain and flush until the backlog is empty. */
static int pump(can_sock *s, int fd, uint32_t *last, int *in_order)
{
	int got = 0;
	for (int k = 0; k < 100000 && can_sock_flush(s) > 0; k++)
		got += drain(fd, last, in_order);
	return got + drain(fd, last, in_order);
}

static void test_queue(void)
{
	can_sock s;
	int fd[2];
	fake_sock(&s, fd, CAN_TX_QUEUE);
	uint32_t last = UINT32_MAX;
	int in_order = 1, got = 0, queued = 0;
	/* bursts larger than the path, drained between them: nothing lost */
	for (uint32_t i = 0; i < 3000; i++) {
		can_msg f = numbered(i);
		int rc = can_sock_send(&s, &f);
		CHECK(rc >= 0, "send %u rc %d", i, rc);
		queued += rc == 0;
		if (i % 100 == 99)
			got += pump(&s, fd[1], &last, &in_order);
	}
	got += pump(&s, fd[1], &last, &in_order);
	CHECK(queued > 0, "the path never filled (test is void)");
	CHECK(got == 3000 && in_order && s.st.tx_dropped == 0, "QUEUE: bus saw %d of 3000, order %d, "
	      "dropped %llu", got, in_order, (unsigned long long)s.st.tx_dropped);
	printf("ok   QUEUE: %d frames waited in the backlog, bus saw all 3000 in order\n", queued);

	/* a backlog overflow drops the oldest and counts each one */
	uint32_t n = 5000;
	unsigned long long dropped0 = s.st.tx_dropped;
	for (uint32_t i = 0; i < n; i++) {
		can_msg f = numbered(10000 + i);
		can_sock_send(&s, &f);
	}
	unsigned long long dropped = s.st.tx_dropped - dropped0;
	last = UINT32_MAX;
	got = pump(&s, fd[1], &last, &in_order);
	CHECK(dropped > 0 && got + dropped == n && in_order && last == 10000 + n - 1,
	      "overflow: bus %d + dropped %llu != %u (last %u)", got, dropped, n, last);
	printf("ok   QUEUE overflow: %d delivered + %llu dropped-oldest (counted) = %u, newest kept\n", got,
	       dropped, n);
	close(fd[0]);
	close(fd[1]);
}

/* can_sock_send_many: the same policy and counts as one by one, in order */
static void test_many(can_tx_policy pol)
{
	can_sock s;
	int fd[2];
	fake_sock(&s, fd, pol);
	uint32_t last = UINT32_MAX;
	int in_order = 1, got = 0, sent = 0, queued = 0, refused = 0, other = 0;
	can_msg f[20];
	int rc[20];
	for (uint32_t b = 0; b < 150; b++) {
		for (uint32_t i = 0; i < 20; i++)
			f[i] = numbered(b * 20 + i);
		f[7].len = 9; /* a classic frame of 9 bytes: refused, the rest go on */
		size_t n = can_sock_send_many(&s, f, 20, rc);
		int ok = 0;
		for (int i = 0; i < 20; i++) {
			sent += rc[i] == 1, queued += rc[i] == 0, refused += rc[i] == -ENOBUFS;
			other += rc[i] < 0 && rc[i] != -ENOBUFS && !(i == 7 && rc[i] == -EINVAL);
			ok += rc[i] >= 0;
		}
		CHECK(rc[7] == -EINVAL, "batch %u: the 9-byte frame rc %d", b, rc[7]);
		CHECK((int)n == ok, "batch %u: returned %zu, %d sent or queued", b, n, ok);
		if (b % 10 == 9)
			got += pol == CAN_TX_QUEUE ? pump(&s, fd[1], &last, &in_order) : drain(fd[1], &last, &in_order);
	}
	got += pol == CAN_TX_QUEUE ? pump(&s, fd[1], &last, &in_order) : drain(fd[1], &last, &in_order);
	int total = 150 * 19;
	CHECK(other == 0, "unexpected codes: %d", other);
	if (pol == CAN_TX_DROP) {
		CHECK(refused > 0, "DROP many: the path never filled (test is void)");
		CHECK(sent + refused == total && (int)s.st.tx_dropped == refused && got == sent && in_order,
		      "DROP many: sent %d + refused %d of %d, dropped %llu, bus %d", sent, refused, total,
		      (unsigned long long)s.st.tx_dropped, got);
		printf("ok   DROP, in batches: %d sent, %d refused and counted, bus saw %d in order\n", sent,
		       refused, got);
	} else {
		CHECK(queued > 0, "QUEUE many: the path never filled (test is void)");
		CHECK(got == total && in_order && s.st.tx_dropped == 0, "QUEUE many: bus %d of %d, order %d", got,
		      total, in_order);
		printf("ok   QUEUE, in batches: %d waited in the backlog, bus saw all %d in order\n", queued, total);
	}
	close(fd[0]);
	close(fd[1]);
}

/* Frames taken from the kernel in batches are handed out one by one, in
 * order, with their stamps; a datagram that is not a frame is reported in
 * its place; can_sock_wait sees frames already taken. */
static void test_recv_batch(void)
{
	can_sock s;
	int fd[2];
	fake_sock(&s, fd, CAN_TX_DROP);
	int big = 1 << 20;
	setsockopt(fd[0], SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
	int n = 3 * CAN_RX_BATCH + 5;
	for (int i = 0; i < n; i++) {
		struct can_frame k = {.can_id = 0x200, .len = 8};
		uint32_t v = (uint32_t)i;
		memcpy(k.data, &v, sizeof v);
		if (i == 20) { /* not a CAN frame */
			char junk[5] = "junk";
			CHECK(write(fd[1], junk, sizeof junk) == (ssize_t)sizeof junk, "write junk");
		}
		CHECK(write(fd[1], &k, sizeof k) == (ssize_t)sizeof k, "write %d", i);
	}
	can_msg f;
	int got = 0, bad = 0, in_order = 1, rc, waited = -1;
	uint32_t prev = UINT32_MAX;
	while ((rc = can_sock_recv(&s, &f)) == 1 || rc == -EPROTO) {
		if (rc == -EPROTO) {
			bad++;
			continue;
		}
		uint32_t v;
		memcpy(&v, f.data, sizeof v);
		in_order &= prev == UINT32_MAX ? v == 0 : v == prev + 1;
		prev = v;
		got++;
		if (got == 3) /* two more of this batch are taken already: wait says so */
			waited = can_sock_wait(&s, 0);
	}
	CHECK(rc == 0, "the end of the queue: rc %d", rc);
	CHECK(got == n && in_order && bad == 1, "batched receive: %d of %d, order %d, %d not frames", got, n,
	      in_order, bad);
	CHECK(s.st.rx_frames == (uint64_t)n && s.st.rx_bad_size == 1, "counted %llu frames, %llu bad",
	      (unsigned long long)s.st.rx_frames, (unsigned long long)s.st.rx_bad_size);
	CHECK(waited == 1, "can_sock_wait with frames taken already: %d", waited);
	CHECK(can_sock_wait(&s, 0) == 0, "can_sock_wait on an empty queue");
	printf("ok   batched receive: %d frames in order and 1 non-frame in its place, %d a call\n", got,
	       CAN_RX_BATCH);
	close(fd[0]);
	close(fd[1]);
}

int main(void)
{
	test_drop();
	test_queue();
	test_many(CAN_TX_DROP);
	test_many(CAN_TX_QUEUE);
	test_recv_batch();
	return check_done("test_txpolicy");
}
