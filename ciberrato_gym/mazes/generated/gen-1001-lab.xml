<Lab Name="ciberrato-gym maze seed 1001 (4 beacons, loops 0.15)" Height="14" Width="28">
	<Beacon X="3" Y="11" Height="5"/>
	<Beacon X="23" Y="3" Height="2"/>
	<Beacon X="15" Y="1" Height="2"/>
	<Beacon X="27" Y="13" Height="2"/>
	<Target X="3" Y="11" Radius="1"/>
	<Target X="23" Y="3" Radius="1"/>
	<Target X="15" Y="1" Radius="1"/>
	<Target X="27" Y="13" Radius="1"/>
	<Row Pos="12" Height="4" Pattern="        |           |     |              "/>
	<Row Pos="11" Height="4" Pattern="  +--+  +  +  +  +  +  +  +  +--+--+--+  "/>
	<Row Pos="10" Height="4" Pattern="  |  |        |  |     |           |     "/>
	<Row Pos="9" Height="4" Pattern="--+  +  +--+  +--+  +--+--+--+--+--+  +  "/>
	<Row Pos="8" Height="4" Pattern="     |     |           |     |        |  "/>
	<Row Pos="7" Height="4" Pattern="  +--+--+  +--+  +--+  +  +  +  +--+--+  "/>
	<Row Pos="6" Height="4" Pattern="     |     |        |  |     |        |  "/>
	<Row Pos="5" Height="4" Pattern="--+  +--+  +  +  +--+  +--+  +--+--+  +--"/>
	<Row Pos="4" Height="4" Pattern="        |  |  |  |                 |     "/>
	<Row Pos="3" Height="4" Pattern="  +--+  +  +  +  +  +--+--+--+  +  +--+  "/>
	<Row Pos="2" Height="4" Pattern="        |     |              |           "/>
	<Row Pos="1" Height="4" Pattern="  +  +  +--+--+  +--+  +--+  +--+--+  +  "/>
	<Row Pos="0" Height="4" Pattern="  |                    |                 "/>
</Lab>
