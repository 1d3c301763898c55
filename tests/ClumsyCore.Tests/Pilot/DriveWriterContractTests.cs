using Microsoft.Extensions.Logging;

namespace ClumsyCore.Tests.Pilot;

/// <summary>
/// <see cref="DriveWriter"/> as a vehicle's own drive type derives from it, and <see cref="DObject"/>'s
/// single-value commands and its output pushes, in virtual time: arguments, registration, the write
/// time, the refused-write count, the zeroing hooks, and what a disposal does a second time.
/// </summary>
public sealed class DriveWriterContractTests
{
    [Fact]
    public void ADerivedWriter_RefusesBadArguments_AndRegistersItself()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock);
        Assert.Equal("pilot", Assert.Throws<ArgumentNullException>(() => new Lift(null!, "lift")).ParamName);
        Assert.Equal("name", Assert.Throws<ArgumentException>(() => new Lift(pilot, " ")).ParamName);
        Assert.Single(pilot.Writers);

        var lift = new Lift(pilot, "lift");
        Assert.Same(pilot, lift.Pilot);
        Assert.Equal("lift", lift.Name);
        Assert.Equal(new IDriveWriter[] { pilot.DObject, lift }, pilot.Writers);
        Assert.Equal("apply", Assert.Throws<ArgumentNullException>(lift.WriteWithNoAction).ParamName);
    }

    [Fact]
    public void AnAcceptedWrite_StampsItsTime_ARefusedOneIsCountedAndChangesNothing()
    {
        using var vt = new VirtualTime();
        var pilot = new TestPilot(vt.Clock);
        var lift = new Lift(pilot, "lift");
        Assert.Equal(0, lift.LastWriteTimestamp);

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(30));
        Assert.True(lift.Raise(40));
        Assert.Equal(VirtualTime.Ms(30), lift.LastWriteTimestamp);
        Assert.Equal(40, lift.Height);
        Assert.False(lift.IsZero);
        Assert.Equal(0, pilot.RefusedWrites);

        pilot.Dispose(); // zeroes it: ZeroCore under the lock, then OnZeroed
        Assert.Equal(0, lift.Height);
        Assert.Equal(1, lift.Zeroed);
        Assert.True(lift.IsZero);

        vt.Clock.Sleep(TimeSpan.FromMilliseconds(10));
        Assert.False(lift.Raise(80));
        Assert.Equal(0, lift.Height);
        Assert.Equal(VirtualTime.Ms(30), lift.LastWriteTimestamp);
        Assert.Equal(1, pilot.RefusedWrites);
        Assert.False(pilot.DObject.Set(10, 0));
        Assert.Equal(2, pilot.RefusedWrites);
    }

    [Fact]
    public void DisposingTwice_StopsOnce()
    {
        using var vt = new VirtualTime();
        var log = new ListLogger();
        var pilot = new TestPilot(vt.Clock, logger: log);
        pilot.RegisterWriter(new CustomWriter(vt.Clock, "lift", failOnZero: true));

        pilot.Dispose(); // the failing writer is logged, not thrown: Dispose must not throw
        long zeroings = pilot.Zeroings;
        pilot.Dispose();

        Assert.True(pilot.IsDisposed);
        Assert.Equal(zeroings, pilot.Zeroings);
        lock (log.Entries)
        {
            var critical = Assert.Single(log.Entries, e => e.Level == LogLevel.Critical);
            Assert.Equal("Pilot 'test-pilot': zeroing the drives failed.", critical.Message);
        }
    }

    [Fact]
    public void SpeedAndAngle_AreWrittenEachOnItsOwn_AndPushedTogether()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock);
        var output = new CallLog();
        pilot.DObject.AttachOutput(output);

        pilot.DObject.vCmd = 100;
        Assert.Equal((100.0, 0.0), pilot.DObject.Read());
        pilot.DObject.angleCmd = 0.3;
        Assert.Equal((100.0, 0.3), pilot.DObject.Read());
        Assert.Equal(100, pilot.DObject.vCmd);
        Assert.Equal(0.3, pilot.DObject.angleCmd);
        pilot.DObject.vCmd = 0;
        Assert.True(pilot.DObject.IsZero); // speed 0 commands no motion, whatever the angle
        Assert.Equal(0.3, pilot.DObject.angleCmd);
        Assert.True(pilot.DObject.Set(0, 0)); // a command to stand, accepted and pushed as a command, not a zeroing

        Assert.Equal(["Z", "C 100 0", "C 100 0.3", "C 0 0.3", "C 0 0"], output.Calls);
    }

    [Fact]
    public void AttachingToAStandingDriveWithAnAngle_PushesTheAngle_NotAZero()
    {
        using var vt = new VirtualTime();
        using var pilot = new TestPilot(vt.Clock, drives: 2);
        DObject first = pilot.DObject;
        DObject second = pilot.Writers.OfType<DObject>().Last();
        first.Set(0, 0.2);
        second.Set(50, 0);
        var a = new CallLog();
        var b = new CallLog();

        first.AttachOutput(a);
        second.AttachOutput(b);

        Assert.Equal(["C 0 0.2"], a.Calls);
        Assert.Equal(["C 50 0"], b.Calls);
    }

    [Fact]
    public void ARefusedWrite_IsNotPushed_AndTheZeroIsTheLastThingTheOutputHeard()
    {
        using var vt = new VirtualTime();
        var pilot = new TestPilot(vt.Clock);
        var output = new CallLog();
        pilot.DObject.AttachOutput(output);
        pilot.DObject.Set(100, 0.1);

        pilot.Dispose();
        Assert.False(pilot.DObject.Set(200, 0.2));
        pilot.DObject.vCmd = 300;

        Assert.Equal(["Z", "C 100 0.1", "Z"], output.Calls);
        Assert.Equal((0.0, 0.0), pilot.DObject.Read());
        Assert.Equal(2, pilot.RefusedWrites);
    }

    /// <summary>A vehicle's own drive type: a lift height, with the zeroing hooks counted.</summary>
    private sealed class Lift(PilotBase pilot, string name) : DriveWriter(pilot, name)
    {
        private double _height;
        private int _zeroed;

        public double Height => Volatile.Read(ref _height);

        public int Zeroed => Volatile.Read(ref _zeroed);

        public override bool IsZero => Height == 0;

        public bool Raise(double height) => TryWrite(static s => s.Self._height = s.height, (Self: this, height));

        public void WriteWithNoAction() => TryWrite<int>(null!, 0);

        protected override void ZeroCore()
        {
            Assert.True(WriterLock.IsHeldByCurrentThread);
            _height = 0;
        }

        protected override void OnZeroed()
        {
            Assert.False(WriterLock.IsHeldByCurrentThread);
            Assert.Equal(0, _height);
            Interlocked.Increment(ref _zeroed);
        }
    }

    /// <summary>An output keeping its calls.</summary>
    private sealed class CallLog : IDriveOutput
    {
        private readonly Lock _lock = new();
        private readonly List<string> _calls = [];

        public string[] Calls
        {
            get
            {
                lock (_lock)
                {
                    return [.. _calls];
                }
            }
        }

        public void Command(double speed, double angle) => Add(FormattableString.Invariant($"C {speed} {angle}"));

        public void Zero() => Add("Z");

        public void KeepAlive() => Add("K");

        private void Add(string call)
        {
            lock (_lock)
            {
                _calls.Add(call);
            }
        }
    }
}
