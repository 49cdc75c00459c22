/* A DDS peer that is not mnemo and not Fast DDS: Eclipse Cyclone DDS 0.10 with C types that
 * Cyclone's own idlc generated from idl/. It reads one mnemo topic and prints each sample it
 * decoded as one line, so a test can compare the values with what mnemo published:
 *   cyclone_peer DOMAIN health|frames COUNT TIMEOUT_S
 *   health service=memory state=1 counters=12 version=0.1.0
 *   frame robot=robot_0 seq=3 320x240 color=230400 depth=153600 detections=2
 * Prints "cyclone-ready" once its reader exists and "cyclone-matched" once it matched a writer;
 * exits 0 after COUNT samples, 1 on timeout.
 * Its reader is reliable (a best-effort one lost whole frames under load: one lost UDP fragment of
 * the ~9 of a 320x240 frame loses the sample) and volatile, which matches every mnemo writer. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <dds/dds.h>

#include "health.h"
#include "sensor.h"

int main(int argc, char** argv) {
  if (argc != 5) {
    fprintf(stderr, "usage: cyclone_peer DOMAIN health|frames COUNT TIMEOUT_S\n");
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const char* which = argv[2];
  const int count = atoi(argv[3]);
  const dds_duration_t timeout = DDS_SECS(atoi(argv[4]));
  const int health = strcmp(which, "health") == 0;
  if (!health && strcmp(which, "frames") != 0) {
    fprintf(stderr, "cyclone_peer: unknown topic kind '%s'\n", which);
    return 2;
  }
  dds_entity_t pp = dds_create_participant(domain, NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "cyclone_peer: dds_create_participant: %s\n", dds_strretcode(-pp));
    return 1;
  }
  dds_entity_t topic = health ? dds_create_topic(pp, &mnemo_msg_Health_desc, "mnemo/health", NULL, NULL)
                              : dds_create_topic(pp, &mnemo_msg_Frame_desc, "mnemo/camera/frames", NULL, NULL);
  if (topic < 0) {
    fprintf(stderr, "cyclone_peer: dds_create_topic: %s\n", dds_strretcode(-topic));
    return 1;
  }
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 8);
  /* mnemo writes raw frames in the partition of their host, "mnemo.host.<hostname>". */
  dds_entity_t parent = pp;
  if (!health) {
    char host[256] = {0}, partition[300];
    gethostname(host, sizeof host - 1);
    snprintf(partition, sizeof partition, "mnemo.host.%s", host);
    dds_qos_t* sq = dds_create_qos();
    dds_qset_partition1(sq, partition);
    parent = dds_create_subscriber(pp, sq, NULL);
    dds_delete_qos(sq);
  }
  dds_entity_t reader = dds_create_reader(parent, topic, qos, NULL);
  dds_delete_qos(qos);
  if (reader < 0) {
    fprintf(stderr, "cyclone_peer: dds_create_reader: %s\n", dds_strretcode(-reader));
    return 1;
  }
  dds_entity_t ws = dds_create_waitset(pp);
  dds_entity_t rc = dds_create_readcondition(reader, DDS_ANY_STATE);
  dds_waitset_attach(ws, rc, reader);
  printf("cyclone-ready\n");
  fflush(stdout);
  int got = 0, matched = 0;
  const dds_time_t deadline = dds_time() + timeout;
  while (got < count) {
    const dds_time_t now = dds_time();
    if (now >= deadline) break;
    if (!matched) {
      dds_subscription_matched_status_t st;
      if (dds_get_subscription_matched_status(reader, &st) == DDS_RETCODE_OK && st.current_count > 0) {
        matched = 1;
        printf("cyclone-matched\n");
        fflush(stdout);
      }
    }
    const dds_time_t slice = DDS_MSECS(100) < deadline - now ? DDS_MSECS(100) : deadline - now;
    if (dds_waitset_wait(ws, NULL, 0, slice) <= 0) continue;
    void* samples[4] = {NULL, NULL, NULL, NULL};
    dds_sample_info_t infos[4];
    const dds_return_t n = dds_take(reader, samples, infos, 4, 4);
    for (dds_return_t i = 0; i < n && got < count; ++i) {
      if (!infos[i].valid_data) continue;
      if (health) {
        const mnemo_msg_Health* h = (const mnemo_msg_Health*)samples[i];
        printf("health service=%s state=%d counters=%u version=%s\n", h->service, (int)h->state, h->counters._length, h->version);
      } else {
        const mnemo_msg_Frame* f = (const mnemo_msg_Frame*)samples[i];
        printf("frame robot=%s seq=%llu %ux%u color=%u depth=%u detections=%u\n", f->robot_id, (unsigned long long)f->seq,
               f->intrinsics.width, f->intrinsics.height, f->color._length, f->depth._length, f->detections._length);
      }
      fflush(stdout);
      ++got;
    }
    if (n > 0) dds_return_loan(reader, samples, n);
  }
  dds_delete(pp);
  if (got < count) {
    fprintf(stderr, "cyclone_peer: %d of %d samples before the timeout\n", got, count);
    return 1;
  }
  return 0;
}
