<Lab Name="bad beacon" Width="28" Height="14">
	<Beacon X="three" Y="11" Height="5"/>
</Lab>
