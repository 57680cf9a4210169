<Lab Name="target outside" Width="28" Height="14">
	<Beacon X="3" Y="11" Height="5"/>
	<Target X="3" Y="-2" Radius="1"/>
</Lab>
