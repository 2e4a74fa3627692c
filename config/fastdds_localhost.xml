<?xml version="1.0" encoding="UTF-8"?>
<!--
  Copyright 2026 monowheel_sim developers

  Licensed under the Apache License, Version 2.0 (the "License");
  you may not use this file except in compliance with the License.
  You may obtain a copy of the License at

      http://www.apache.org/licenses/LICENSE-2.0

  Unless required by applicable law or agreed to in writing, software
  distributed under the License is distributed on an "AS IS" BASIS,
  WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
  See the License for the specific language governing permissions and
  limitations under the License.
-->
<!--
  Loopback-only Fast DDS: every socket of a participant binds 127.0.0.1, so no other host can
  discover it or send it anything, and it cannot send to another host (docs/security.md).

  Use it with ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT, which leaves the transports to this
  file. Under LOCALHOST, rmw_fastrtps adds a UDP transport of its own that no profile can
  restrict, and that transport binds a wildcard send socket (0.0.0.0) and one send socket on
  the address of every other network interface. Fast DDS 3 (Kilted) reads this file from
  FASTDDS_DEFAULT_PROFILES_FILE, Fast DDS 2 (Jazzy) from FASTRTPS_DEFAULT_PROFILES_FILE; with
  SKIP_DEFAULT_XML_FILE=1 a DEFAULT_FASTDDS_PROFILES.xml (DEFAULT_FASTRTPS_PROFILES.xml) in the
  working directory cannot override it. python -m monowheel_sim.ros_environment prints all of
  this as shell commands. The elements used are in the XML schema of both Fast DDS versions
  (test/test_network.py validates the file against the installed one).
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <!-- UDP on loopback only: input and output sockets bind 127.0.0.1. The allowlist is the
           successor of interfaceWhiteList (deprecated, and warned about at every start). -->
      <transport_descriptor>
        <transport_id>monowheel_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaces>
          <allowlist>
            <interface name="127.0.0.1"/>
          </allowlist>
        </interfaces>
        <!-- Discovery sends to the ports of participant ids 0..31 on 127.0.0.1 (the default
             is 4, too few for a launch file's worth of processes; rmw_fastrtps uses 32 for
             LOCALHOST). -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
      <!-- Shared memory between processes of this host: no socket at all. -->
      <transport_descriptor>
        <transport_id>monowheel_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="monowheel_loopback" is_default_profile="true">
      <rtps>
        <builtin>
          <!-- An explicit unicast discovery locator: without one, Fast DDS also listens for
               multicast discovery (239.255.0.1), on a socket bound to the group address. The
               port is left to Fast DDS (the well-known port of the participant id). -->
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <!-- Without multicast, discovery announces itself to the other participants'
               ports on this host. -->
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>monowheel_loopback_udp</transport_id>
          <transport_id>monowheel_shm</transport_id>
        </userTransports>
        <!-- No built-in UDP transport (it binds 0.0.0.0). -->
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
