<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS 2.9 profiles of mtqwale. Why each topic has its QoS: deploy/README.md. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- 8 MiB shared-memory segments: weight and batch samples are 100-400 KB. -->
      <transport_descriptor>
        <transport_id>mtq_shm</transport_id>
        <type>SHM</type>
        <segment_size>8388608</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>mtq_udp</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <!-- One host or several: SHM between local processes, UDP (multicast discovery) across hosts. -->
    <participant profile_name="mtq_participant" is_default_profile="true">
      <rtps>
        <name>mtqwale</name>
        <builtin>
          <discovery_config>
            <!-- a killed process is forgotten after 3 s, not Fast DDS's default 20 s -->
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>mtq_shm</transport_id>
          <transport_id>mtq_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- The launcher's discovery servers (`fastdds discovery -x mtq_discovery_server@this file`):
         a 3 s lease like every process's, so that after a server restart its clients drop the
         old one within 3 s and register again with everything they publish and read. -->
    <participant profile_name="mtq_discovery_server">
      <rtps>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- UDP only: for hosts that do not share /dev/shm (containers). -->
    <participant profile_name="mtq_participant_udp">
      <rtps>
        <name>mtqwale</name>
        <builtin>
          <discovery_config>
            <!-- a killed process is forgotten after 3 s, not Fast DDS's default 20 s -->
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>mtq_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- status: One sample per process every 500 ms. TRANSIENT_LOCAL depth 1 so that `mtq status` (a late joiner) gets every process's latest state at once. -->
    <data_writer profile_name="status_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="status_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- transitions: actor -> replay batches. RELIABLE + KEEP_ALL: when the replay server's rate
         limiter holds inserts back it stops taking, the reader's 8-sample history and the writer's
         8-sample history fill and the actor's write blocks (flow control, so the update-to-data ratio
         holds). The writer's history is no deeper than the reader's: with 64 the held-back actors
         kept the replay server and themselves busy (7.5 against 4.3 CPU-s of the replay server in a
         3,000-update demo cluster) and the learner beside them made 0.77-0.87 of its standalone
         updates/s against 0.97 with 8 (bench/demo_tax.sh, docs/performance.md); one writer's
         throughput into the replay server fell 11 %, to 70,000 transitions/s. VOLATILE: after a
         replay restart the actor itself resends its last 256 batches, in order, and the server
         keeps only what its WAL lacks, by (actor id, sequence number). -->
    <data_writer profile_name="transitions_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>8</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
          <allocated_samples>8</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>1</sec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <!-- A batch the replay server's full reader queue rejected is sent again
           after the next heartbeat: at Fast DDS's default 3 s period a drain
           under backpressure crawled at ~3 batches/s; 50 ms keeps up. -->
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="transitions_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>8</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
          <allocated_samples>8</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- policy: Latest-value topic: a joining actor gets the newest policy at once; older versions are worthless. -->
    <data_writer profile_name="policy_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="policy_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- discriminator: Latest-value topic, like policy. -->
    <data_writer profile_name="discriminator_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="discriminator_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- sample_request: Learner/discriminator -> replay. VOLATILE: a request is only meaningful to the server that is up now; requesters re-ask on timeout. -->
    <data_writer profile_name="sample_request_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="sample_request_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- sample_reply: Replay -> requester, addressed by role and id; VOLATILE for the same reason. -->
    <data_writer profile_name="sample_reply_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="sample_reply_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- metrics: Episode and training records for live monitors; the files in the run folder are the record of truth. -->
    <data_writer profile_name="metrics_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>512</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="metrics_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>512</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- control: Commands (stop, export_prior). VOLATILE so that a restarted process never replays an old stop. -->
    <data_writer profile_name="control_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="control_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- monitor: mtq-topic on the transitions topic; best effort and volatile so that a
         monitor never holds back the actors (flow control) or asks for history. -->
    <data_reader profile_name="monitor_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- Fast DDS's own statistics writers (dds.statistics) take this profile by its name. Its
         default history of 10 per instance is overwritten before the reader's pull
         arrives, and the reader then gets nothing (Fast DDS docs, statistics
         troubleshooting); 100 leaves room. Pull mode and transient local as its default. -->
    <data_writer profile_name="GENERIC_STATISTICS_PROFILE">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
      </qos>
      <propertiesPolicy>
        <properties>
          <property><name>fastdds.push_mode</name><value>false</value></property>
        </properties>
      </propertiesPolicy>
    </data_writer>
  </profiles>
</dds>
