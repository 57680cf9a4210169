<Lab Name="no width" Height="14">
	<Target X="3" Y="11" Radius="1"/>
</Lab>
