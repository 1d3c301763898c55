using ClumsyCore;

namespace Clumsy.Sim.Tests;

/// <summary>SimulatedFloor: vehicles see each other's bodies with their obstacle sensors and collide with each other.</summary>
public sealed class FloorTests
{
    private static SimulatedVehicle At(DriveClock clock, string name, double x, double y, double heading) =>
        new(name, clock, SimulatedVehicleOptions.Ideal with { StartX = x, StartY = y, StartHeading = heading }) { Timeout = TimeSpan.FromSeconds(60) };

    [Fact]
    public void AVehicleAhead_IsSeenAtTheDistanceToItsBody()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var a = At(clock, "a", 0, 0, 0);
        using var b = At(clock, "b", 5000, 0, 0);
        Assert.Equal(double.PositiveInfinity, a.ReadObstacle().Distance); // not on a floor: unseen

        var floor = new SimulatedFloor();
        floor.Add(a);
        floor.Add(b);
        Assert.Equal(new[] { a, b }, floor.Vehicles);
        Assert.Same(floor, a.Floor);

        // a's front is at 1300 mm (wheelbase 1000 + overhang 300), b's rear at 5000 − 300.
        Assert.Equal(3400, a.ReadObstacle().Distance, 6);
        Assert.Equal(double.PositiveInfinity, b.ReadObstacle().Distance); // b looks away from a

        // b turned across the aisle: its side, 400 mm before its axle, is what a sees.
        using var c = At(clock, "c", 3000, -500, Math.PI / 2);
        floor.Add(c);
        Assert.Equal(3000 - 400 - 1300, a.ReadObstacle().Distance, 6);
    }

    [Fact]
    public void AVehicleBesideTheCorridor_IsNotSeen_OneReachingIntoIt_Is()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var a = At(clock, "a", 0, 0, 0);
        using var b = At(clock, "b", 4000, 820, 0); // its near side at y = 420, a's corridor ends at 400
        var floor = new SimulatedFloor();
        floor.Add(a);
        floor.Add(b);
        Assert.Equal(double.PositiveInfinity, a.ReadObstacle().Distance);

        using var c = At(clock, "c", 4000, 780, 0); // its near side at y = 380: inside
        floor.Add(c);
        Assert.Equal(4000 - 300 - 1300, a.ReadObstacle().Distance, 6);
    }

    [Fact]
    public void Reversing_TheSensorLooksBehind()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var a = At(clock, "a", 0, 0, 0);
        using var b = At(clock, "b", -4000, 0, 0); // its front at −4000 + 1300
        var floor = new SimulatedFloor();
        floor.Add(a);
        floor.Add(b);
        a.DObject.Set(-200, 0);
        clock.Sleep(TimeSpan.FromMilliseconds(10));
        double d = a.ReadObstacle().Distance;
        Pose pose = a.TruePose;
        Assert.Equal(pose.X - 300 - (-4000 + 1300), d, 6);
    }

    [Fact]
    public void DrivingIntoAnother_IsACollisionForBoth_TheProtectiveFieldStopsShortOfIt()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        {
            using var a = At(clock, "a", 0, 0, 0);
            using var b = At(clock, "b", 4000, 0, 0);
            var floor = new SimulatedFloor();
            floor.Add(a);
            floor.Add(b);
            DriveTask blind = DriveTask.WaitDriveTaskBegin(new SteeringLineFollowing { Pilot = a, srcX = 0, srcY = 0, dstX = 8000, dstY = 0, basespeed = 800 }.Follow());
            Assert.Equal(0, blind.Wait());
            Assert.True(a.Collided);
            Assert.True(b.Collided, "b, standing, is hit too: it checks its clearance when its physics advances");
        }

        {
            using var a = At(clock, "a", 0, 0, 0);
            using var b = At(clock, "b", 4000, 0, 0);
            var floor = new SimulatedFloor();
            floor.Add(a);
            floor.Add(b);
            DriveTask guarded = DriveTask.WaitDriveTaskBegin(new SteeringLineFollowing { Pilot = a, srcX = 0, srcY = 0, dstX = 8000, dstY = 0, basespeed = 800 }.Follow());
            guarded.DoUntil(new ProtectiveFieldCheck { Pilot = a, brakeLag = 0 }.Get());
            Assert.Equal(1, guarded.Wait());
            clock.Sleep(TimeSpan.FromSeconds(2));
            Assert.False(a.Collided);
            Assert.False(b.Collided);
            Assert.InRange(a.MinObstacleClearance, 1, 300);
        }
    }

    [Fact]
    public void AVehicleJoinsOneFloorOnce()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var a = At(clock, "a", 0, 0, 0);
        var floor = new SimulatedFloor();
        floor.Add(a);
        Assert.Contains("already on a floor", Assert.Throws<InvalidOperationException>(() => floor.Add(a)).Message, StringComparison.Ordinal);
        Assert.Throws<InvalidOperationException>(() => new SimulatedFloor().Add(a));
        Assert.Single(floor.Vehicles);
        Assert.Throws<ArgumentNullException>(() => floor.Add(null!));
    }

    [Fact]
    public void Sensing_OtherVehicles_AllocatesNothing()
    {
        var clock = DriveClock.CreateVirtual();
        using var p = clock.Participate("test");
        using var a = At(clock, "a", 0, 0, 0);
        using var b = At(clock, "b", 5000, 0, 0);
        using var c = At(clock, "c", 5000, 3000, 0);
        var floor = new SimulatedFloor();
        floor.Add(a);
        floor.Add(b);
        floor.Add(c);
        a.DObject.Set(300, 0);
        a.ReadObstacle();
        clock.Sleep(TimeSpan.FromMilliseconds(20));
        long before = GC.GetAllocatedBytesForCurrentThread();
        for (int i = 0; i < 100; i++)
        {
            a.ReadObstacle();
            a.ReadPose();
        }

        Assert.Equal(0, GC.GetAllocatedBytesForCurrentThread() - before);
    }
}
