<Lab Name="huge" Width="1e9" Height="1e9">
	<Beacon X="3" Y="11" Height="5"/>
	<Target X="3" Y="11" Radius="1"/>
</Lab>
