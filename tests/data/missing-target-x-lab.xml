<Lab Name="bad target" Width="28" Height="14">
	<Target Y="11" Radius="1"/>
</Lab>
