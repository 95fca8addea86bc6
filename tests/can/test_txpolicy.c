/* SPDX-License-Identifier: GPL-3.0-or-later */
/*
 * test_txpolicy.c - a full transmit path is handled by an explicit policy
 * and nothing is lost silently.  The socket's descriptor is swapped for one
 * end of a non-blocking datagram socket pair with a small buffer, which
 * fills just as a CAN interface's queue does (EAGAIN/ENOBUFS); the other
 * end plays the bus and must see every frame that was not counted dropped,
 * in order.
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

int main(void)
{
	test_drop();
	test_queue();
	return check_done("test_txpolicy");
}
