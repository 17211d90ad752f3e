<?xml version="1.0" encoding="UTF-8"?>
<!-- cyclonedds-realtime.xml: the loopback-only default config plus real-time scheduling of Cyclone DDS's
     own threads (augurd --dds-config /etc/augur/cyclonedds-realtime.xml, or "dds_config").
     recv receives everything (see MultipleReceiveThreads below); tev sends heartbeats and retransmits. SCHED_FIFO needs CAP_SYS_NICE or an RLIMIT_RTPRIO that allows the
     priority (systemd: CPUSchedulingPolicy= in augurd.service, or LimitRTPRIO=). Pinning the process
     to cores is the unit's CPUAffinity= (or taskset); Cyclone 0.10 has no per-thread affinity. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
    <!-- One receive thread for every socket: Cyclone 0.10.2 accepts no settings for "recvUC", the
         extra thread it otherwise starts for unicast data, so this makes the data path take "recv". -->
    <Internal><MultipleReceiveThreads>false</MultipleReceiveThreads></Internal>
    <Threads>
      <Thread Name="recv"><Scheduling><Class>realtime</Class><Priority>40</Priority></Scheduling></Thread>
      <Thread Name="tev"><Scheduling><Class>realtime</Class><Priority>30</Priority></Scheduling></Thread>
    </Threads>
  </Domain>
</CycloneDDS>
